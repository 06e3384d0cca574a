"""The paper's experiments on trained policies, one module each (table1, zero_shot, dataset_size,
data_hours, fk_only, dagger, teachers), over what they share: resumable runs and per-hand scores
(runs), GET-Zero's published numbers (paper), tables and plots (report)."""
