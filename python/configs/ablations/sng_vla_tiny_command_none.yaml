# Command ablation: SNG-VLA of configs/sng_vla_tiny_command.yaml trained without navigation (the command ablation's 'removed').
# configs/sng_vla_tiny_command.yaml with model.navigation none (held to it by tests/test_reproduce.py).
model:
  preset: tiny
  name: sng_vla_tiny_command_none
  arch: sng_vla
  navigation: none
  cameras: [front, front_narrow]
data:
  kind: sng
  root: data/junctions       # sng-world generate --recipe junctions --out data/junctions --scenes 450 --seed 0
  num_workers: 1
train:
  epochs: 40           # cap; training normally stops earlier at the validation plateau
  batch_size: 32
  lr: 5.0e-4
  seed: 0
  schedule: plateau    # warm-up, then constant; x0.5 after 2 epochs without a better val l2_mean
  lr_patience: 2
  lr_factor: 0.5
  stop_metric: l2_mean
  patience: 6          # stop after 6 epochs without a better val l2_mean (> 0.005 m); best.pt kept
  min_delta: 0.005
  checkpoint_every: 200  # [steps] last.pt also mid-epoch; resume with --resume auto
  threads: 1          # one thread per process: on a shared 2-core machine 2 threads oversubscribe
  out_dir: runs/sng_vla_tiny_command_none
