# SMC-FTC (eqs. 4.24-4.27) with u_c = -f-hat from the momentum bank on every joint from
# t = 0 (compensation: always); the STW-TOSM bank gives its velocity (chapter 4).
name: ftc_smc_momentum_always
kind: controller
controller: {type: smc_ftc, fhat_source: momentum, compensation: always}
fdi:
  observer:
    - {type: stw_tosmo, scheme: dos, residual: fault}
    - {type: momentum}
  detector: {type: threshold, persistence: 0.02, startup: 1.0}
supervisor: {response: auto}
