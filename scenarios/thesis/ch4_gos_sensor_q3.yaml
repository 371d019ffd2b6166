# ch4_gos: an abrupt additive sensor bias of 0.02 rad on q3 at 15.0 s, 40 s run.
# STW third-order SM observer (eq. 4.18 as Levant's differentiator), GOS: observer i reads every sensor but i, residual r_i = max_{j!=i}|y_j - q^_j^(i)|; thesis table 4.1 (1 - I).
# Default encoder noise and model mismatch; zero initial conditions (q1 at home 0.9 m).
# Look at: the alarm.* columns after 15.0 s: the residuals that fire form row q3 of
# table 4.1 (anat-mj fdi-tables measures it); fhat.q3 against tau_act.q3 - tau_cmd.q3
# for an actuator fault.
name: ch4_gos_sensor_q3
duration: 40.0
seed: 0
faults:
  - {id: sensor_bias_q3, target: sensor, joint: q3, type: bias, magnitude: 0.02, onset: 15.0}
robot: {model: anat5}
initial: {q: {q1: 0.9, q2: 0.0, q3: 0.0, q4: 0.0, q5: 0.0}}
reference: {type: sine, amplitude: {q2: 0.3, q3: 0.2, q4: 0.2, q5: 0.2}, frequency: 0.1}
fdi:
  observer: {type: stw_tosmo, scheme: gos, residual: output}
  detector: {type: threshold, calibration: ch4_gos_fault_free.calibration.json, persistence: 0.005, startup: 1.0}
controller: {type: pd, kp: [2000.0, 5.8, 5.8, 5.8, 5.8], kd: [400.0, 4.2, 4.2, 4.2, 4.2]}
# Detection and isolation only, as in §4.2: with reconfiguration the q_j feedback comes
# from GOS observer j, which reads every sensor but j and so runs open loop on joint j
# (docs/thesis-notes.md); `anat-mj fdi-tables` measures that variant too.
supervisor: {reconfigure: false}
output: {rerun: false}
