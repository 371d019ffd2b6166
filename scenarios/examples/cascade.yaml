# A cascade started on a condition (docs/faults.md, "Triggers"): q3's motor gains a
# 2 N*m bias once q3 has been above 0.15 rad for 50 ms; 0.2 s after that onset its
# neighbour q2 is overloaded (a 1 N*m bias) for 1 s. The momentum bank of chapter 3
# watches both.
# Look at: summary.json's faults[].onset and faults[].trigger (fired_at, the tick at
# which the condition had held for 50 ms; onset one tick later), fault.motor_q3 and
# fault.overload_q2 rising at those rows, and events/faults in the rerun viewer.
name: cascade
robot: {model: anat5}
duration: 6.0
seed: 0
initial: {q: {q1: 0.9, q2: 0.0, q3: 0.0, q4: 0.0, q5: 0.0}}
reference: {type: sine, amplitude: {q2: 0.3, q3: 0.2, q4: 0.2, q5: 0.2}, frequency: 0.1}
faults:
  - id: motor_q3
    target: actuator
    joint: q3
    type: bias
    magnitude: 2.0
    start: {signal: q.q3, above: 0.15, for: 0.05}
  - id: overload_q2
    target: actuator
    joint: q2
    type: bias
    magnitude: 1.0
    start: {event: onset, fault: motor_q3, delay: 0.2}
    stop: {event: onset, fault: overload_q2, delay: 1.0}
fdi:
  observer: {type: momentum}
  # the fault-free calibration of the chapter-3 momentum runs (same arm, reference and PD)
  detector: {type: threshold, calibration: ../thesis/ch3_momentum_fault_free.calibration.json, persistence: 0.02, startup: 1.0}
controller: {type: pd, kp: [2000.0, 5.8, 5.8, 5.8, 5.8], kd: [400.0, 4.2, 4.2, 4.2, 4.2]}
supervisor: {response: none}
output: {rerun: true}
