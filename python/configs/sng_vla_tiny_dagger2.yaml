# DAgger round 2: the round-1 model (configs/sng_vla_tiny_dagger.yaml) drives the training maps
# again (new routes: --seed 1), the expert (with its hard stop for a red line it can still make,
# GiveWayPolicy.red_too_close) labels its states; trained on with 30,000 expert samples.
# Round 1's data is left out: it was labelled before that expert fix, and its labels of a
# creeping ego just before a red line run the line.
#   .venv/bin/python python/export.py --checkpoint runs/sng_vla_tiny_dagger/last.pt \
#       --out runs/sng_vla_tiny_dagger.pt
#   .venv/bin/python -m sng.eval.cli onpolicy --planner node_noguard:runs/sng_vla_tiny_dagger.pt \
#       --map TRAIN_MAPS_DIR --routes 3 --min-route-m 150 --max-route-m 400 --seed 1 --out data/onpolicy2
#   cd python && ../.venv/bin/python train.py --config configs/sng_vla_tiny_dagger2.yaml
# dagger2w (the model that drove round 3, configs/sng_vla_tiny_dagger3.yaml): one more epoch
# with the on-policy data drawn twice and 10,000 expert samples:
#   ../.venv/bin/python train.py --config configs/sng_vla_tiny_dagger2.yaml \
#       train.init_from=runs/sng_vla_tiny_dagger2/last.pt data.extra_repeat=2 \
#       data.max_train_samples=10000 train.out_dir=runs/sng_vla_tiny_dagger2w
model:
  preset: tiny
  name: sng_vla_tiny_dagger2
  arch: sng_vla
  navigation: path_tbt
  cameras: [front, front_narrow]
  lights: true
data:
  kind: sng
  root: data/junctions       # the base run's data (the token table must be the same)
  extra_roots: [data/onpolicy2]
  extra_repeat: 1
  max_train_samples: 30000   # of data/junctions' train split, spread evenly (+ all on-policy)
  num_workers: 1
  path_noise: true
  nav_dropout: 0.2
  val_filter: junction
train:
  init_from: runs/sng_vla_tiny_dagger/last.pt   # round 1, the model that drove data/onpolicy2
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
  out_dir: runs/sng_vla_tiny_dagger2
