# Parameters of the plant node (flexlink_sim plant): ros2 run flexlink_sim plant --ros-args
# --params-file share/flexlink_sim/config/plant.yaml. Defaults: the paper's link and grid.
# Unknown names and bad values stop the node at start (exit 2), naming them.
/**:
  ros__parameters:
    mode: realtime            # realtime (wall-clock ticks) | lockstep (/clock, waits for torque)
    duration: 0.0             # s of sample time, then the node ends; 0: until stopped
    watchdog_timeout: 0.1     # s without a fresh torque_applied → zero torque (realtime)
    lockstep_resend: 1.0      # s before an unanswered sample is published again (lockstep)
    clock_period: 0.01        # s of sample time between /clock messages (lockstep)
    profile_period: 0.01      # s between deflection_profile messages
    shape_period: 0.02        # s between link_shape markers
    min_subscribers: 1        # joint_states subscriptions to wait for before sample 0
    realtime_priority: 0      # SCHED_FIFO priority of the tick thread; 0: normal scheduling
    busy_wait: 0.0            # s at the end of each period spun, not slept (e.g. 2.0e-4)
    samples_file: ""          # .npz of every sample and the tick timing, written at the end
    executor: events          # events (rclpy EventsExecutor) | single (SingleThreadedExecutor)
    cdr: true                 # loop topics as pre-serialized CDR (false: message objects)
    plant:
      period: 0.001           # s: the hardware (control) rate, 1 kHz
      n_elements: 19          # finite-difference grid: l / 19 = 0.0221 m (the paper's)
      integrator: zoh         # zoh (exact step) | fd (the paper's explicit scheme)
      fd_dt: 3.75e-05         # s: largest step of the fd integrator
      sensors: ideal          # ideal | rig (encoder + strain gauge, below)
      initial_state: paper    # paper: c(nu, 0) = 0.5 nu^2 | rest
      xi0: 0.0                # rad: initial hub angle
      torque_limit: 10.0      # N m: actuator saturation; beyond it torques are clipped
      link:                   # Quanser rotary flexible link (model.md section 1)
        EI: 0.157
        T: 0.01
        l: 0.419
        m: 0.1
        C: 0.04
        I: 0.0038
      # rig: the rig-like sensors' parameters (sensors: rig), e.g.
      #   rig: {encoder_counts: 4096, noise_std_v: 0.005, seed: 0}
      # defaults in flexlink_sim.sensors.RigSensorConfig (SRV02 encoder, Q2-USB ADC).
