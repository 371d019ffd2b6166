# Every thesis reproduction (scenarios/thesis/) in one sweep: one run each, at its own
# seed. The base list is an implicit axis 'base'; group the summary by it.
#   anat-mj sweep scenarios/sweeps/thesis.yaml   (prints the measured signature tables;
#   anat-mj report sweeps/thesis writes them, with the plots, to report/report.md)
name: thesis
base:
  - ../thesis/ch3_hgo_exp_fault_free.yaml
  - ../thesis/ch3_hgo_exp_sensor_q1.yaml
  - ../thesis/ch3_hgo_exp_sensor_q2.yaml
  - ../thesis/ch3_hgo_exp_sensor_q3.yaml
  - ../thesis/ch3_hgo_exp_sensor_q4.yaml
  - ../thesis/ch3_hgo_exp_sensor_q5.yaml
  - ../thesis/ch3_hgo_fault_free.yaml
  - ../thesis/ch3_hgo_pd_fault_free.yaml
  - ../thesis/ch3_hgo_pd_sensor_q1.yaml
  - ../thesis/ch3_hgo_pd_sensor_q2.yaml
  - ../thesis/ch3_hgo_pd_sensor_q3.yaml
  - ../thesis/ch3_hgo_pd_sensor_q4.yaml
  - ../thesis/ch3_hgo_pd_sensor_q5.yaml
  - ../thesis/ch3_hgo_sensor_q1.yaml
  - ../thesis/ch3_hgo_sensor_q2.yaml
  - ../thesis/ch3_hgo_sensor_q3.yaml
  - ../thesis/ch3_hgo_sensor_q4.yaml
  - ../thesis/ch3_hgo_sensor_q5.yaml
  - ../thesis/ch3_stw_uio_actuator_q1.yaml
  - ../thesis/ch3_stw_uio_actuator_q2.yaml
  - ../thesis/ch3_stw_uio_actuator_q3.yaml
  - ../thesis/ch3_stw_uio_actuator_q4.yaml
  - ../thesis/ch3_stw_uio_actuator_q5.yaml
  - ../thesis/ch3_stw_uio_fault_free.yaml
  - ../thesis/ch4_ftc_pd_free.yaml
  - ../thesis/ch4_ftc_pd_q1.yaml
  - ../thesis/ch4_ftc_pd_q2.yaml
  - ../thesis/ch4_ftc_pd_q3.yaml
  - ../thesis/ch4_ftc_pd_q4.yaml
  - ../thesis/ch4_ftc_pd_q5.yaml
  - ../thesis/ch4_ftc_smc_ftc_free.yaml
  - ../thesis/ch4_ftc_smc_ftc_q1.yaml
  - ../thesis/ch4_ftc_smc_ftc_q2.yaml
  - ../thesis/ch4_ftc_smc_ftc_q3.yaml
  - ../thesis/ch4_ftc_smc_ftc_q4.yaml
  - ../thesis/ch4_ftc_smc_ftc_q5.yaml
  - ../thesis/ch4_ftc_stw_sosm_ftc_free.yaml
  - ../thesis/ch4_ftc_stw_sosm_ftc_q1.yaml
  - ../thesis/ch4_ftc_stw_sosm_ftc_q2.yaml
  - ../thesis/ch4_ftc_stw_sosm_ftc_q3.yaml
  - ../thesis/ch4_ftc_stw_sosm_ftc_q4.yaml
  - ../thesis/ch4_ftc_stw_sosm_ftc_q5.yaml
  - ../thesis/ch4_gos_fault_free.yaml
  - ../thesis/ch4_gos_sensor_q1.yaml
  - ../thesis/ch4_gos_sensor_q2.yaml
  - ../thesis/ch4_gos_sensor_q3.yaml
  - ../thesis/ch4_gos_sensor_q4.yaml
  - ../thesis/ch4_gos_sensor_q5.yaml
group_by: [base]
