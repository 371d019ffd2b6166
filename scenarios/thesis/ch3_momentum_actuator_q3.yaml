# ch3_momentum: an abrupt additive actuator bias of 2.0 N*m on q3 at 3.0 s, 10 s run.
# generalized-momentum observer (De Luca & Mattone 2003; docs/observers.md), default tuning, residuals |r_j|, r = K (p - p0 - int(tau - beta + Mdot qd + r)) -> dtau_j; thesis identity signature (as table 3.2).
# Default encoder noise and model mismatch; zero initial conditions (q1 at home 0.9 m).
# Look at: the alarm.* columns after 3.0 s: the residuals that fire form row q3 of
# the identity (anat-mj fdi-tables --scheme ch3_momentum measures it); fhat.q3 against tau_act.q3 - tau_cmd.q3
# for an actuator fault.
name: ch3_momentum_actuator_q3
duration: 10.0
seed: 0
faults:
  - {id: actuator_bias_q3, target: actuator, joint: q3, type: bias, magnitude: 2.0, onset: 3.0}
robot: {model: anat5}
initial: {q: {q1: 0.9, q2: 0.0, q3: 0.0, q4: 0.0, q5: 0.0}}
reference: {type: sine, amplitude: {q2: 0.3, q3: 0.2, q4: 0.2, q5: 0.2}, frequency: 0.1}
fdi:
  observer: {type: momentum}
  detector: {type: threshold, calibration: ch3_momentum_fault_free.calibration.json, persistence: 0.02, startup: 1.0}
controller: {type: pd, kp: [2000.0, 5.8, 5.8, 5.8, 5.8], kd: [400.0, 4.2, 4.2, 4.2, 4.2]}
# Detection and isolation only, as in chapter 3 (its PD, eq. 3.36, takes no f̂;
# accommodation is chapter 4's, §4.4): without this the loop would subtract f̂
# from the PD's command after the isolation (docs/fault-tolerance.md).
supervisor: {response: none}
output: {rerun: false}
