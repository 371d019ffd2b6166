# Claim (b) of issue 7 against the fault's size: STW-SOSM-FTC on the chapter-4 run
# (40 s, abrupt additive actuator bias at 15 s, noise and model mismatch on), the bias
# swept on q1 [N], q3 and q5 [N·m]; magnitude 0 is the fault-free reference. The ch4
# scenarios themselves (50 N, 2 N·m) are unchanged; this is a characterisation, not a
# tuning (docs/control.md, "Why claim (b) fails"). 21 runs, ~3 s of CPU each:
#   anat-mj sweep scenarios/sweeps/ftc_magnitude.yaml -j 2
# then (b) = tracking_rmse_post_fault.<joint> / the magnitude-0 row's, per joint.
name: ftc_magnitude
base: ../thesis/ch4_ftc_stw_sosm_ftc_q3.yaml
set:
  output.rerun: false
zip:
  faults[0].joint: [q3, q1, q1, q1, q1, q1, q3, q3, q3, q3, q3, q3, q3, q3, q5, q5, q5, q5, q5, q5, q5]
  faults[0].magnitude: [0.0, 1.0, 5.0, 10.0, 25.0, 50.0, 0.01, 0.02, 0.05, 0.1, 0.25, 0.5, 1.0, 2.0, 0.02, 0.05, 0.1, 0.25, 0.5, 1.0, 2.0]
seeds: 1
