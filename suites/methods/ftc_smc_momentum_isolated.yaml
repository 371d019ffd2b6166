# SMC-FTC (eqs. 4.24-4.27) with u_c = -f-hat from the momentum bank switched on for a
# joint once the supervisor isolates its actuator (compensation: isolated).
name: ftc_smc_momentum_isolated
kind: controller
controller: {type: smc_ftc, fhat_source: momentum, compensation: isolated}
fdi:
  observer:
    - {type: stw_tosmo, scheme: dos, residual: fault}
    - {type: momentum}
  detector: {type: threshold, persistence: 0.02, startup: 1.0}
supervisor: {response: auto}
