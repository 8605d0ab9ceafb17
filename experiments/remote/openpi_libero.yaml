# System 2 from a real openpi policy server (e.g. `uv run scripts/serve_policy.py
# --env LIBERO` on a GPU machine, reached through an ssh tunnel to 127.0.0.1:8000),
# System 1 local. openpi's LIBERO client conventions: 224 px padded views under
# observation/image and observation/wrist_image, an 8-D state (eef position,
# axis-angle, gripper qpos) under observation/state, the instruction under prompt, and
# the first 5 of the returned actions executed (replan_steps). The sixth is kept as
# the redundant action for fusion, so the server must return at least 6 (pi0 LIBERO
# returns 10). These are the kind's defaults, written out. docs/remote_policies.md says
# what differs from LIBERO (cameras, action scaling) and what was not tried here.
experiment: openpi_libero
system: fixed-every-4-openpi-s2
clock: lockstep
suite: spatial
trials: 2
fusion: true
slow_policy:
  kind: websocket
  executable: 5
  redundant: 1
  websocket:
    url: ws://127.0.0.1:8000
    image_keys: {agentview: observation/image, eye_in_hand: observation/wrist_image}
    state_key: observation/state
    prompt_key: prompt
    image_size: 224
    resize: pad
    state_layout: [ee_pos, ee_axis_angle, fingers_signed]
    request_timeout_s: 10.0   # a GPU pi0 answers in ~0.1 s; the first call compiles (JAX) and may take longer
    connect_timeout_s: 5.0
    reconnect_initial_s: 0.5
    reconnect_max_s: 10.0
fast_policy: {kind: ems-model, model: models/s1, executable: 4, redundant: 0}
switcher: {kind: every-k, every_k: 4}
