# The shipped model with the traffic-light input (model.lights: the nearest light on the route
# ahead, as perception reports it; cpp/features/light_features.h), warm-started from a
# sng_vla_tiny run (configs/sng_vla_tiny.yaml) and fine-tuned: the base model follows the route
# but cannot see a red light in time on its cameras.
#   cd python && ../.venv/bin/python train.py --config configs/sng_vla_tiny.yaml
#   cd python && ../.venv/bin/python train.py --config configs/sng_vla_tiny_lights.yaml
# The recorded run (models/README.md, the DAgger chain) started from seed 1's base run:
# train.init_from=runs/sng_vla_tiny_seed1/last.pt (configs/sng_vla_tiny.yaml train.seed=1).
model:
  preset: tiny
  name: sng_vla_tiny_lights
  arch: sng_vla
  navigation: path_tbt
  cameras: [front, front_narrow]
  lights: true
data:
  kind: sng
  root: data/junctions       # the base run's data (the token table must be the same)
  num_workers: 1
  path_noise: true
  nav_dropout: 0.2
  val_filter: junction
train:
  init_from: runs/sng_vla_tiny/last.pt   # the base run (weights only; the light encoder is new)
  epochs: 2
  batch_size: 32
  lr: 3.0e-4
  weight_decay: 0.01
  warmup_ratio: 0.03
  seed: 0
  schedule: cosine
  stop_metric: l2_mean
  patience: 0
  checkpoint_every: 200
  threads: 1
  out_dir: runs/sng_vla_tiny_lights
