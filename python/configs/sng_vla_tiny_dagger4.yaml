# DAgger round 4: the round-3 model (configs/sng_vla_tiny_dagger3.yaml) drives new training-map
# routes (--seed 3); trained on rounds 3 and 4 with 20,000 expert samples, the same recipe as
# round 3 (pose weights 1 / t, targets held before a red line). Round 3's model stood for
# minutes at roundabout entries (its plans ~1 m at 4 s while the ring was free): its own
# standing states, labelled by the expert, are in round 4.
#   .venv/bin/python python/export.py --checkpoint runs/sng_vla_tiny_dagger3/last.pt \
#       --out runs/sng_vla_tiny_dagger3.pt
#   .venv/bin/python -m sng.eval.cli onpolicy --planner node_noguard:runs/sng_vla_tiny_dagger3.pt \
#       --map TRAIN_MAPS_DIR --routes 3 --min-route-m 150 --max-route-m 400 --seed 3 --out data/onpolicy4
#   cd python && ../.venv/bin/python train.py --config configs/sng_vla_tiny_dagger4.yaml
model:
  preset: tiny
  name: sng_vla_tiny_dagger4
  arch: sng_vla
  navigation: path_tbt
  cameras: [front, front_narrow]
  lights: true
data:
  kind: sng
  root: data/junctions       # the base run's data (the token table must be the same)
  extra_roots: [data/onpolicy3, data/onpolicy4]
  extra_repeat: 1
  max_train_samples: 20000   # of data/junctions' train split, spread evenly (+ all on-policy)
  num_workers: 1
  path_noise: true
  nav_dropout: 0.2
  hold_at_red: true
  val_filter: junction
train:
  init_from: runs/sng_vla_tiny_dagger3/last.pt   # the model that drove data/onpolicy4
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
  out_dir: runs/sng_vla_tiny_dagger4
