# The four controllers over 2 500 fault histories (10 000 runs of 10 s); see
# flexlink_campaign/spec.py for every key. Ranges [low, high] are drawn uniformly, lists of
# words are a uniform choice; history i draws from numpy.random.default_rng([seed, i]).
name: faults-2500
seed: 1
histories: 2500
duration: 10.0
xi_d: 0.7853981633974483
controllers:
  - {controller: diftc}
  - {controller: pdc}
  - {controller: bc}
  - {controller: ftc}
scenario:
  faults:
    enabled: true
    gap: [0.5, 2.0]            # s of health before each fault
    length: [0.2, 1.0]         # s of fault
    phi: [0.3, 1.0]            # efficiency of (16)
    bias_kind: [constant, exp_decay, sine]
    bias: [-0.1, 0.1]          # N m: value or amplitude of U_f
    bias_rate: [0.1, 1.0]      # 1/s (exp_decay)
    bias_frequency_hz: [0.5, 5.0]
  deadzone: {enabled: true, d_r: [0.9, 1.1], d_l: [1.0, 1.2], rho_r: [0.1, 0.3],
             rho_l: [-0.3, -0.1]}
  plant:
    fraction: 0.1              # EI, T, l, m, C, I each x U(0.9, 1.1)
    initial_state: [paper, rest]
    xi0: 0.0
    sensors: [ideal, rig]      # rig: encoder + strain gauge, noise seeded per history
    noise_std_v: [0.0, 0.01]
    torque_limit: 10.0         # N m; the rig's 1.28 is what `tune` uses
worst: {n: 2, metric: max_abs_cl_after_2s_m}
chunk: 32
