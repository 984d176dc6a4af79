# DAgger round 1 for the light-input model: its own closed-loop states on the training maps,
# labelled by the expert (sng-eval onpolicy; python/sng/eval/README.md "On-policy data"),
# trained on together with the expert's data. The model alone creeps over red stop lines and
# drifts in junctions in closed loop: states the expert's data never shows.
#   cd python && ../.venv/bin/python train.py --config configs/sng_vla_tiny_lights.yaml
#   cd .. && .venv/bin/python python/export.py --checkpoint python/runs/sng_vla_tiny_lights/last.pt \
#       --out runs/sng_vla_tiny_lights.pt
#   .venv/bin/python -m sng.eval.cli onpolicy --planner node_noguard:runs/sng_vla_tiny_lights.pt \
#       --map TRAIN_MAPS_DIR --routes 3 --min-route-m 150 --max-route-m 400 --out data/onpolicy
#   cd python && ../.venv/bin/python train.py --config configs/sng_vla_tiny_dagger.yaml
# TRAIN_MAPS_DIR: the maps of data/junctions' train split (manifest "shards", split train).
model:
  preset: tiny
  name: sng_vla_tiny_dagger
  arch: sng_vla
  navigation: path_tbt
  cameras: [front, front_narrow]
  lights: true
data:
  kind: sng
  root: data/junctions       # the base run's data (the token table must be the same)
  extra_roots: [data/onpolicy]
  extra_repeat: 1
  max_train_samples: 30000   # of data/junctions' train split, spread evenly (+ all on-policy)
  num_workers: 1
  path_noise: true
  nav_dropout: 0.2
  val_filter: junction
train:
  init_from: runs/sng_vla_tiny_lights/last.pt   # the model that drove data/onpolicy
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
  threads: 1
  out_dir: runs/sng_vla_tiny_dagger
