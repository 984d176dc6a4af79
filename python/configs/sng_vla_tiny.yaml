# The shipped model: tiny SNG-VLA with the full SNG (path 4 x 10 m + TBT) on the default world.
#   cd python && ../.venv/bin/python train.py --config configs/sng_vla_tiny.yaml
model:
  preset: tiny
  name: sng_vla_tiny
  arch: sng_vla
  navigation: path_tbt
data:
  kind: sng
  root: data/sng-default
  num_workers: 1
  path_noise: true
train:
  epochs: 4            # sized to ~30 min on the shared 2-core machine
  batch_size: 32
  lr: 5.0e-4
  weight_decay: 0.01
  warmup_ratio: 0.03
  seed: 0
  threads: 1          # one thread per process: on a shared 2-core machine 2 threads oversubscribe
  out_dir: runs/sng_vla_tiny
