# Parameters of the fault-injector node (flexlink_faults injector). Defaults: the paper's
# dead-zone (5) and faults (40), the same values as the library's injector.yaml. Set
# config_file to a YAML in the library's format to use it instead of the sections below.
/**:
  ros__parameters:
    config_file: ""
    command_timeout: 0.5      # s without torque_command before saying they stopped
    executor: events
    cdr: true                 # loop topics as pre-serialized CDR (false: message objects)
    deadzone:
      enabled: true
      d_r: 1.0
      d_l: 1.1
      rho_r: 0.2
      rho_l: -0.2
    faults:
      enabled: true
      kind: paper40           # none | paper40 | intervals | random | stuck
      paper40:                # varpi = phi U + amplitude exp(-rate t) on (o-1, o), o odd
        phi: 0.5
        amplitude: 0.1
        rate: 0.2
        horizon: 0.0          # s, no fault from then on; 0: the faults recur for ever
      intervals:              # fault j on [t_s[j], t_e[j]): varpi = phi[j] U + bias[j]
        t_s: [1.0]
        t_e: [2.0]
        phi: [0.5]
        bias: [0.0]
      random:                 # seeded recurring faults up to horizon; ranges [low, high]
        seed: 0
        horizon: 10.0
        gap: [0.5, 2.0]
        length: [0.2, 1.0]
        phi: [0.5, 1.0]
        bias: [-0.1, 0.1]
      stuck:                  # actuator frozen at its last output on [t_s[j], t_e[j])
        t_s: [1.0]
        t_e: [2.0]
