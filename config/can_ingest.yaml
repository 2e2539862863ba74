# can_ingest: where J1939 frames come from, replay, staleness and diagnostics.
# Start with another source: --ros-args -p source.type:=log -p source.log_path:=drive.log
can_ingest:
  ros__parameters:
    source:
      type: "live"                 # live | bag | log
      interface: "socketcan"       # any python-can interface
      channel: "can0"
      bitrate: 250000              # J1939-11 (250 kbit/s); socketcan takes it from `ip link`
      reconnect_min_s: 0.5         # back-off after a lost bus: 0.5, 1, 2, ... s
      reconnect_max_s: 30.0
      silence_reopen_s: 5.0        # reopen a live bus silent this long; 0 = only on errors
      bag_path: ""
      bag_topic: "from_can_bus"    # what ros2_socketcan publishes
      log_path: ""
      reorder_window_s: 2.0        # recorded frames: put back in order within 2 s, older = late
      clock_jump_s: 2.0            # a stamp further ahead is a jump ...
      clock_confirm_frames: 20     # ... a clock step once 20 frames agree, else rejected
    replay:
      rate: 1.0                    # x real time; 0.0 = as fast as possible
      loop: false
      exit_at_end: false
      start_delay_s: 1.0           # wall time for subscribers to appear first ...
      wait_for_subscribers: 0      # ... or (> 0) until every topic has this many, at most that
      publish_clock: true          # bag / log: /clock from frame times (use_sim_time)
      clock_period_s: 0.01
      max_lead_s: 1.0              # flow control: <= 1 s of frame time ahead of estimate, advice
      wait_for_consumers_s: 15.0   # paced: first frame once estimator and advisor are matched
      expect_consumers: false      # true: also wait for them to appear (launch files)
    diagnostics:
      period_s: 1.0
      source_stale_s: 2.0
    stale:
      timeout_s: 2.5               # 10 Hz .. 1 Hz PGNs (EEC1, CCVS1, ETC2, VDS, AMB, ...)
      # PGNs sent rarely or on request: CVW (10 s), EC1 / RC (5 s or on request), VDHR, TIRE1
      slow_signals: ["gross_combination_weight_kg", "powered_vehicle_weight_kg",
                     "engine_reference_torque_nm", "retarder_reference_torque_nm",
                     "total_distance_m", "tire_temperature_c"]
      slow_timeouts_s: [30.0, 30.0, 30.0, 30.0, 5.0, 30.0]
      # never received in learning_period_s of traffic: ERROR if required, else OK (not sent)
      required_signals: ["wheel_speed_mps", "engine_speed_rad_s",
                         "actual_engine_torque_fraction", "current_gear"]
      learning_period_s: 60.0
    frame_id: "base_link"
    fix_frame_id: "gnss"
    hardware_id: ""
    engine_reference_torque_nm: 0.0     # 0 = wait for EC1 (SPN 544)
    retarder_reference_torque_nm: 0.0   # 0 = wait for RC (SPN 556)
    batch_period_s: 0.01                # decode and publish the received frames every 10 ms
    publish_signals: "subscribed"       # vehicle/* per signal: while subscribed | always | never
