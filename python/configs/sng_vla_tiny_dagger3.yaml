# DAgger round 3: the round-2 model with its on-policy data weighed twice (dagger2w, the
# command in configs/sng_vla_tiny_dagger2.yaml's header) drives new training-map routes
# (--seed 2); trained on rounds 2 and 3 (both labelled by the fixed expert) with 20,000 expert
# samples, the plan's poses weighed by 1 / t: the model's plans kept the current speed for their
# first 0.5 s (the part a 2 Hz replan drives) and braked later in the horizon, so a red line
# crept closer at every replan; an equal-weight L1 barely sees a 0.1 m error at 0.5 s. Targets
# are held before a red line the input shows (data.hold_at_red): where the light turned green
# within the 4 s the expert drove on, which the input cannot tell.
#   .venv/bin/python python/export.py --checkpoint runs/sng_vla_tiny_dagger2w/last.pt \
#       --out runs/sng_vla_tiny_dagger2w.pt
#   .venv/bin/python -m sng.eval.cli onpolicy --planner node_noguard:runs/sng_vla_tiny_dagger2w.pt \
#       --map TRAIN_MAPS_DIR --routes 3 --min-route-m 150 --max-route-m 400 --seed 2 --out data/onpolicy3
#   cd python && ../.venv/bin/python train.py --config configs/sng_vla_tiny_dagger3.yaml
model:
  preset: tiny
  name: sng_vla_tiny_dagger3
  arch: sng_vla
  navigation: path_tbt
  cameras: [front, front_narrow]
  lights: true
data:
  kind: sng
  root: data/junctions       # the base run's data (the token table must be the same)
  extra_roots: [data/onpolicy2, data/onpolicy3]
  extra_repeat: 1
  max_train_samples: 20000   # of data/junctions' train split, spread evenly (+ all on-policy)
  num_workers: 1
  path_noise: true
  nav_dropout: 0.2
  hold_at_red: true
  val_filter: junction
train:
  init_from: runs/sng_vla_tiny_dagger2w/last.pt   # the model that drove data/onpolicy3
  epochs: 1
  batch_size: 32
  lr: 1.0e-4
  weight_decay: 0.01
  warmup_ratio: 0.03
  seed: 0
  schedule: cosine
  stop_metric: l2_mean
  patience: 0
  checkpoint_every: 200
  pose_weights: [8, 4, 2.67, 2, 1.6, 1.33, 1.14, 1]
  threads: 1
  out_dir: runs/sng_vla_tiny_dagger3
