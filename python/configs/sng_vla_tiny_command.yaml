# Ablation: tiny SNG-VLA fed the NAVSIM command instead of the SNG (same model, navigation switch).
#   cd python && ../.venv/bin/python train.py --config configs/sng_vla_tiny_command.yaml
model:
  preset: tiny
  name: sng_vla_tiny_command
  arch: sng_vla
  navigation: command
data:
  kind: sng
  root: data/sng-default
  num_workers: 1
train:
  epochs: 4            # sized to ~30 min on the shared 2-core machine
  batch_size: 32
  lr: 5.0e-4
  seed: 0
  threads: 1          # one thread per process: on a shared 2-core machine 2 threads oversubscribe
  out_dir: runs/sng_vla_tiny_command
