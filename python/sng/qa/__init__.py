"""SNG-QA: question-answer pairs about driving samples, in the paper's three parts (global
planning, local planning, waypoints), checked by reading the answers back into facts.

Modules: ``facts`` (ground truth of a sample), ``phrases`` (the answer language, vocabulary,
token table), ``grounded`` (the annotator from facts), ``staged`` + ``openai_api`` (the paper's
staged VLM annotation over an OpenAI-compatible endpoint), ``parse`` (answers -> claims),
``validate`` (accuracy, consistency, language), ``corrupt`` (seeded wrong answers for measuring
the validator), ``generate`` (the dataset pipeline), ``evaluate`` (scoring model answers), ``cli``.
See README.md beside this file.
"""
