"""``lerobot-get bench``: benchmarks that print JSON, one module each, above the stages they time.

``sim`` (batched control steps against the raw mj_step rate), ``policy`` (GET training against the
matmul peak and an ``nn.TransformerEncoder`` reference, the ``lerobot-train`` data path,
``select_action`` latency), ``distill`` (scoring, DAgger collection and training against the
simulator alone), ``ppo_update`` (``bench ppo-update``: the expert trainer's PPO update, fp32 against
bf16 autocast). Training stages import no benchmark: the rate expert manifests record is
:func:`lerobot_get.sim.step_rate.machine_step_rate`.
"""
