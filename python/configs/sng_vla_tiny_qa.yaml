# SNG-VLA-QA, tiny preset: the shipped tiny SNG-VLA (configs/sng_vla_tiny.yaml) that also answers
# SNG-QA questions, the answer text first, then the waypoint queries read it (SimLingo-style).
#   sng-qa generate --data data/junctions --out data/junctions-qa      # the QA pairs (~5 a sample)
#   cd python && ../.venv/bin/python train.py --config configs/sng_vla_tiny_qa.yaml
model:
  preset: tiny
  name: sng_vla_tiny_qa
  arch: sng_vla
  navigation: path_tbt
  cameras: [front, front_narrow]
  qa: true
  decoder:
    vocab_size: 2304       # the TBT + SNG-QA word table has 2,182 ids (tiny's 256 holds TBT only)
    max_prompt_tokens: 48  # questions without the navigation preamble: <= ~30 tokens
    max_answer_tokens: 160 # the plan answer runs up to ~132 tokens with BOS/EOS
data:
  kind: sng
  root: data/junctions
  num_workers: 1
  path_noise: true
  nav_dropout: 0.2     # on the items without text only (an answer about the TBT needs the TBT)
  val_filter: junction
qa:
  root: data/junctions-qa
  types: [plan, navigation, scene, decision, trajectory]
  plain_share: 0.2        # a fifth of the items train the trajectory-only forward the runtime plans with
  trajectory_weight: 1.0  # the L1 as in the planning-only config
  text_weight: 1.0        # answer cross-entropy per token; SimLingo sums the two unweighted
train:
  epochs: 6
  batch_size: 32
  lr: 1.0e-3
  weight_decay: 0.01
  warmup_ratio: 0.03
  seed: 0
  schedule: cosine
  stop_metric: l2_mean    # planning of the trajectory-only forward, as the model without QA
  patience: 3
  min_delta: 0.005
  checkpoint_every: 200
  threads: 1
  out_dir: runs/sng_vla_tiny_qa
