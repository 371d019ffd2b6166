# STW-SOSM-FTC (chapter 4) with u_c = -f-hat from the momentum bank on every joint.
name: ftc_stw_sosm_momentum
kind: controller
controller: {type: stw_sosm_ftc, fhat_source: momentum}
fdi:
  observer:
    - {type: stw_tosmo, scheme: dos, residual: fault}
    - {type: momentum}
  detector: {type: threshold, persistence: 0.02, startup: 1.0}
supervisor: {response: auto}
