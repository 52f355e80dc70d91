# Parameters of the controller node (flexlink_control controller). The gains themselves live
# in gains.yaml (gains_file, empty: the installed share/flexlink_control/config/gains.yaml);
# any one of the chosen controller's gains can be overridden here as gains.<key>, e.g.
#   gains:
#     k_p: 10.0
# and every value is checked by flexlink_control.gains.validate_gains at start.
/**:
  ros__parameters:
    controller: diftc         # diftc | pdc | bc | ftc
    xi_d: 0.7853981633974483  # rad, reference hub angle (pi/4); may be set while running
    sample_period: 0.001      # s: the plant's period (the adaptive laws' Euler step)
    gains_file: ""
    sample_timeout: 0.5       # s without joint_states before saying they stopped
    executor: events
    cdr: true                 # loop topics as pre-serialized CDR (false: message objects)
