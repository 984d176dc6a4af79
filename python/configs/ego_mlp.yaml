# Baseline: ego-status MLP (AD-MLP-like) with the driving command; no camera, no SNG.
model:
  preset: tiny
  name: ego_mlp
  arch: ego_mlp
  navigation: command
data:
  kind: sng
  root: data/sng-default
  num_workers: 1
train:
  epochs: 12
  batch_size: 64
  lr: 1.0e-3
  seed: 0
  threads: 1
  out_dir: runs/ego_mlp
