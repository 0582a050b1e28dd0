"""Table 1 of the paper as typed configs: one :class:`RowConfig` per row, budgets as :class:`Profile`.

Rows follow the paper's Table 1 (structure / demos / interventions columns). ``learner`` names a
builder in :data:`share_rl_algos.baselines.BASELINES`, which also holds each learner's algorithm
defaults (SHaRe-RL's BC term, Q-filter, temperature and discount); a row's ``algo_kwargs`` only state
what it changes. Rows without a learner are evaluated, not trained (``Human``: the scripted expert
operator drives every step; ``Random``: uniform random actions).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

from share_rl_algos.baselines import baseline_kwargs, merge_kwargs


@dataclass(frozen=True)
class Profile:
    """A training budget, equal for every learner of a table.

    :param name: profile name (``quick``, ``paper``, ``tiny``).
    :param total_steps: env steps (10 Hz control steps) per run.
    :param eval_every: env steps between deterministic evaluations without interventions.
    :param eval_episodes: rollouts per evaluation during training.
    :param final_eval_episodes: rollouts of the final evaluation (the table's numbers).
    :param checkpoint_every: env steps between checkpoints (model + buffers + histories).
    :param generalization_episodes: rollouts per unseen connector (SHaRe-RL rows only).
    :param wall_budget_s: also stop training after this much wall-clock time (evaluations included);
        ``None`` = env steps only. For comparisons at equal wall time on this machine.
    :param stop_at_success: also stop training at the first evaluation whose success rate reaches this
        (``None`` = never): time-to-target measurements (``benchmarks/learning_speed.py``).
    """

    name: str
    total_steps: int
    eval_every: int
    eval_episodes: int = 10
    final_eval_episodes: int = 20
    checkpoint_every: int = 1000
    generalization_episodes: int = 20
    wall_budget_s: float | None = None
    stop_at_success: float | None = None

    def __post_init__(self) -> None:
        for key in ("total_steps", "eval_every", "eval_episodes", "final_eval_episodes", "checkpoint_every"):
            if getattr(self, key) < 1:
                raise ValueError(f"Profile.{key} must be >= 1, got {getattr(self, key)}")
        if self.wall_budget_s is not None and not self.wall_budget_s > 0:
            raise ValueError(f"Profile.wall_budget_s must be > 0 seconds or None, got {self.wall_budget_s}")
        if self.stop_at_success is not None and not 0 < self.stop_at_success <= 1:
            raise ValueError(f"Profile.stop_at_success must be in (0, 1] or None, got {self.stop_at_success}")


PROFILES: dict[str, Profile] = {
    # Smoke reproduction: ~1 h for all rows x 2 seeds on 2 CPU cores.
    "quick": Profile("quick", total_steps=3000, eval_every=1000),
    # 20k env steps = 33 min of robot time at 10 Hz, equal for every learner (the paper used 3 h).
    "paper": Profile("paper", total_steps=20_000, eval_every=2000),
    # The paper's 3 h of robot time at 10 Hz, counted as env steps of the learned primitive: 3 x 3600 x 10.
    # The scripted primitives around it (MP1 approach, MP3 snap-in and hold, MP6 retract: ~0.5 s plus ~4 s
    # after a success) are not counted, so this is the most RL steps 3 h can hold; the paper's learners
    # had fewer. Buffers reach ~3.6 GB per run (33 KB a transition), hence sparser checkpoints.
    "paper-budget": Profile("paper-budget", total_steps=108_000, eval_every=6000, checkpoint_every=5000),
    # Algorithm choices at equal wall time (benchmarks/share_rl_variants.py): 15 min per run with
    # 2 runs sharing the 2 cores, whatever the env steps.
    "equal-wall": Profile("equal-wall", total_steps=20_000, eval_every=1000, generalization_episodes=0,
                          wall_budget_s=900.0),
    # Time to 95 % (benchmarks/learning_speed.py): one run alone, evaluated every 500 env steps.
    "speed": Profile("speed", total_steps=20_000, eval_every=500, generalization_episodes=0, stop_at_success=0.95),
    # CI end-to-end check of the pipeline only (numbers are meaningless).
    "tiny": Profile("tiny", total_steps=120, eval_every=60, eval_episodes=1, final_eval_episodes=1,
                    checkpoint_every=60, generalization_episodes=1),
}


#: Random-shift augmentation for every row: the paper's methods share one image pipeline, "cropped and
#: downsampled to a local view, augmented with random shifts" (2 pre-encoded shifted copies per frame).
DEFAULT_IMAGE_SHIFTS = 2


@dataclass(frozen=True)
class RowConfig:
    """One row of Table 1.

    :param row: the row's name in ``table1.json``.
    :param learner: baseline builder name, or ``None`` for the evaluated-only rows.
    :param controller: ``"expert"`` / ``"random"`` for rows without a learner.
    :param vision: wrist-camera features in the observation.
    :param demos: offline demonstrations loaded into the demo buffer (0 = none).
    :param interventions: the scripted corrective operator takes over during training.
    :param image_shifts: shifted copies of each frame encoded for random-shift augmentation
        (:data:`DEFAULT_IMAGE_SHIFTS` for every row; 0 = off; see
        :class:`share_rl_algos.vision.EncodedImageWrapper`).
    :param algo_kwargs: extra keyword arguments of the algorithm.
    :param description: one line for the Markdown table.
    :param base: for a variant outside Table 1, the row it changes (by one setting, which the
        experiments report as its ``changes``); ``None`` for the Table-1 rows.
    """

    row: str
    learner: str | None
    controller: str | None = None
    vision: bool = True
    demos: int = 20
    interventions: bool = True
    image_shifts: int = DEFAULT_IMAGE_SHIFTS
    algo_kwargs: dict = field(default_factory=dict)
    description: str = ""
    base: str | None = None

    @property
    def structured(self) -> bool:
        """Whether the row uses the MP-Net (the AMP env) rather than 6-DoF end-to-end control."""
        return self.learner not in ("SAC_dense", "HIL-SERL")

    @property
    def trains(self) -> bool:
        return self.learner is not None


#: The SHaRe-RL learner's actor before its spread was bounded (docs/notes.md, "The intervention rate"):
#: SB3's bound on the pre-squash log standard deviation, 2. Every variant that describes the row as it was
#: before then carries it.
WIDE_STD = {"policy_kwargs": {"log_std_max": 2.0}}
#: SHaRe-RL's BC term is Q-filtered (``share_rl_algos.baselines``); the variants below that predate the
#: Q-filter's adoption switch it off.
PLAIN_BC = {"bc_q_filter": False, **WIDE_STD}
#: The SHaRe-RL learner's temperature before it was capped (docs/notes.md, "Temperature and discount"):
#: auto-tuned from 0.01 without a bound.
AUTO_TEMPERATURE = {"ent_coef_max": None, **WIDE_STD}
#: The temperature kept at its initial 0.01 instead of learned.
FIXED_TEMPERATURE = {"ent_coef": 0.01, "ent_coef_max": None, **WIDE_STD}

_ROWS = (
    RowConfig("SAC_dense", "SAC_dense", demos=0, interventions=False,
              description="SB3 SAC, 6-DoF end-to-end, dense reward"),
    RowConfig("HIL-SERL", "HIL-SERL", description="RLPD (HIL-SERL preset), 6-DoF, demos + interventions"),
    RowConfig("SHaRe-BC", "SHaRe-BC", description="interactive BC (HG-DAgger style) on the MP-Net"),
    RowConfig("SHaRe-RL", "SHaRe-RL",
              description="RLPD + Q-filtered BC on the MP-Net, demos + interventions, vision"),
    # PPO's importance ratio compares the acting policy (unshifted map) with the updated one on a randomly
    # shifted map: a ratio != 1 before any update, which clipping then acts on (DrAC, Raileanu et al. 2021).
    RowConfig("SHaRe-RL_PPO", "PPO", demos=0, interventions=False, image_shifts=0,
              description="SB3 PPO on the MP-Net (no random shifts: on-policy)"),
    # The paper's no-demos row has neither demos nor interventions (Table 1, "Demos"/"Interventions" columns).
    RowConfig("SHaRe-RL_no-demos", "SHaRe-RL", demos=0, interventions=False,
              description="SHaRe-RL without demos and interventions"),
    RowConfig("SHaRe-RL_no-interventions", "SHaRe-RL", interventions=False,
              description="SHaRe-RL without interventions"),
    RowConfig("SHaRe-RL_no-vision", "SHaRe-RL", vision=False,
              description="SHaRe-RL without the wrist camera"),
    RowConfig("Human", None, controller="expert", demos=0, interventions=False,
              description="scripted expert operator (SpaceMouse persona)"),
    RowConfig("Random", None, controller="random", demos=0, interventions=False,
              description="uniform random actions on the MP-Net"),
)
ROWS: dict[str, RowConfig] = {r.row: r for r in _ROWS}

#: SHaRe-RL variants outside Table 1, each with one setting changed from its ``base``: the plain-BC
#: SHaRe-RL (``SHaRe-RL_plain-bc``, the row's definition until the Q-filter won) and the RLPD presets
#: on top of it, and SHaRe-RL without random-shift augmentation; run by ``benchmarks/share_rl_variants.py``
#: next to ``SHaRe-RL``.
VARIANTS: dict[str, RowConfig] = {r.row: r for r in (
    RowConfig("SHaRe-RL_plain-bc", "SHaRe-RL", algo_kwargs=dict(PLAIN_BC),
              description="SHaRe-RL with a plain (unfiltered) BC term", base="SHaRe-RL_wide-std"),
    RowConfig("SHaRe-RL_rlpd-preset", "SHaRe-RL", algo_kwargs={**PLAIN_BC, "preset": "rlpd"},
              description="plain-BC SHaRe-RL with the RLPD paper's preset (E 10, m 2, UTD 20)",
              base="SHaRe-RL_plain-bc"),
    RowConfig("SHaRe-RL_hil-serl-preset", "SHaRe-RL", algo_kwargs={**PLAIN_BC, "preset": "hil-serl"},
              description="plain-BC SHaRe-RL with HIL-SERL's preset (E 2, UTD 1, gamma 0.97)",
              base="SHaRe-RL_plain-bc"),
    RowConfig("SHaRe-RL_no-shift-aug", "SHaRe-RL", image_shifts=0,
              description="SHaRe-RL without random-shift augmentation (the Table-1 rows before it became the "
                          "default)", base="SHaRe-RL"),
)}

#: The experiments behind the SHaRe-RL actor's spread bound (docs/notes.md, "The intervention rate"), trained
#: with ``share-rl train`` on the paper profile and measured by ``benchmarks/interventions.py`` and
#: ``benchmarks/intervention_triggers.py``: the row as it was, and the two changes tried on it.
SPREAD_VARIANTS: dict[str, RowConfig] = {r.row: r for r in (
    # The row before its actor's spread was bounded; its v3 runs are the SHaRe-RL row's trained at e79732c.
    RowConfig("SHaRe-RL_wide-std", "SHaRe-RL", algo_kwargs=dict(WIDE_STD),
              description="SHaRe-RL as trained until its actor's spread was bounded: SB3's bound (std <= 7.4)",
              base="SHaRe-RL"),
    # The operator's one-axis-at-a-time actions are a mix of 0 and +-1 per axis; the NLL fits a wide Gaussian
    # to that mix, the squared error only the mean (docs/notes.md, "The intervention rate").
    RowConfig("SHaRe-RL_mse-bc", "SHaRe-RL", algo_kwargs={"bc_loss": "mse", **WIDE_STD},
              description="SHaRe-RL with a squared-error BC term on the policy's deterministic action instead of "
                          "the demo action's NLL", base="SHaRe-RL_wide-std"),
    # The NLL keeps y and c narrow but widens x where the demos mix 0 and -1; a bound on the spread keeps the
    # NLL. The experiment behind the row's bound (same settings as SHaRe-RL since).
    RowConfig("SHaRe-RL_std-1", "SHaRe-RL", algo_kwargs={"policy_kwargs": {"log_std_max": 0.0}},
              description="SHaRe-RL with the policy's pre-squash standard deviation bounded at 1 (SB3's bound: 7.4)",
              base="SHaRe-RL_wide-std"),
)}

#: The experiments behind the SHaRe-RL learner's temperature and discount (run by
#: ``benchmarks/cycle_time.py``): the row before its temperature was capped (``SHaRe-RL_auto-temperature``),
#: then one setting at a time. Auto-tuned, the temperature climbed from 0.01 to ~0.8 (SHaRe-RL) and ~1.2
#: (no-interventions) in the paper-profile runs: the BC term holds the policy's entropy far below the
#: -|A|/2 target, so log(alpha) only grows, and once alpha * log(pi) and the BC term, both O(1), outweigh
#: Q <= 1 of the sparse reward, training episodes lengthen and fail. With alpha fixed the discount is
#: what prices time: a success t steps away is worth gamma^t, so gamma 0.97 (HIL-SERL's) makes each step
#: cost ~3 % of Q instead of ~1 %.
CYCLE_TIME_VARIANTS: dict[str, RowConfig] = {r.row: r for r in (
    RowConfig("SHaRe-RL_auto-temperature", "SHaRe-RL", algo_kwargs=dict(AUTO_TEMPERATURE),
              description="SHaRe-RL as trained until its temperature was capped: auto-tuned from 0.01, no bound",
              base="SHaRe-RL_wide-std"),
    RowConfig("SHaRe-RL_fixed-temperature", "SHaRe-RL", algo_kwargs=dict(FIXED_TEMPERATURE),
              description="SHaRe-RL with the temperature fixed at 0.01 instead of auto-tuned from 0.01",
              base="SHaRe-RL_auto-temperature"),
    RowConfig("SHaRe-RL_fixed-temperature_gamma-0.97", "SHaRe-RL", algo_kwargs={**FIXED_TEMPERATURE, "gamma": 0.97},
              description="fixed-temperature SHaRe-RL with gamma 0.97 instead of 0.99",
              base="SHaRe-RL_fixed-temperature"),
)}

#: Does the auto-tuned temperature cause the no-interventions collapse? The row before its temperature was
#: capped, and the same with the temperature fixed at 0.01; run by ``benchmarks/temperature.py`` (with
#: ``SHaRe-RL_fixed-temperature``).
TEMPERATURE_VARIANTS: dict[str, RowConfig] = {r.row: r for r in (
    RowConfig("SHaRe-RL_no-interventions_wide-std", "SHaRe-RL", interventions=False, algo_kwargs=dict(WIDE_STD),
              description="SHaRe-RL without interventions as trained until its actor's spread was bounded",
              base="SHaRe-RL_no-interventions"),
    RowConfig("SHaRe-RL_no-interventions_auto-temperature", "SHaRe-RL", interventions=False,
              algo_kwargs=dict(AUTO_TEMPERATURE),
              description="SHaRe-RL without interventions as trained until its temperature was capped",
              base="SHaRe-RL_no-interventions_wide-std"),
    RowConfig("SHaRe-RL_no-interventions_fixed-temperature", "SHaRe-RL", interventions=False,
              algo_kwargs=dict(FIXED_TEMPERATURE),
              description="SHaRe-RL without interventions, temperature fixed at 0.01",
              base="SHaRe-RL_no-interventions_auto-temperature"),
)}

#: Every table of variants outside Table 1.
VARIANT_TABLES = (VARIANTS, SPREAD_VARIANTS, CYCLE_TIME_VARIANTS, TEMPERATURE_VARIANTS)

#: The paper's Table 1 (real robot, 3 h budget): row -> (success %, cycle time s).
PAPER_TABLE1: dict[str, tuple[float, float]] = {
    "SAC_dense": (5, 8.7), "HIL-SERL": (65, 7.4), "SHaRe-BC": (80, 7.4), "SHaRe-RL": (100, 3.5),
    "SHaRe-RL_PPO": (5, 8.8), "SHaRe-RL_no-demos": (35, 7.9), "SHaRe-RL_no-interventions": (45, 7.5),
    "SHaRe-RL_no-vision": (10, 8.8), "Human": (100, 4.5), "Random": (5, 8.9),
}


def get_row(name: str) -> RowConfig:
    """A Table-1 row, or a variant of one of the :data:`VARIANT_TABLES`."""
    tables = (ROWS, *VARIANT_TABLES)
    for table in tables:
        if name in table:
            return table[name]
    raise ValueError(f"unknown Table-1 row {name!r}; valid: {[n for table in tables for n in table]}")


def algorithm_settings(cfg: RowConfig) -> dict:
    """The algorithm keyword arguments a row trains with: its learner's defaults, then ``algo_kwargs``."""
    return merge_kwargs(baseline_kwargs(cfg.learner) if cfg.learner else {}, cfg.algo_kwargs)


def settings(cfg: RowConfig) -> dict:
    """Every setting of a row, its algorithm's flattened in (the name, description and base left out)."""
    flat = {k: v for k, v in asdict(cfg).items() if k not in ("row", "description", "algo_kwargs", "base")}
    algo = algorithm_settings(cfg)
    if flat.keys() & algo.keys():
        raise ValueError(f"{cfg.row}: algo_kwargs {sorted(flat.keys() & algo.keys())} shadow row settings")
    return {**flat, **algo}


def changes_from_base(cfg: RowConfig) -> dict:
    """The settings a variant changes from its ``base`` row (``{}`` for a Table-1 row)."""
    if cfg.base is None:
        return {}
    mine, base = settings(cfg), settings(get_row(cfg.base))
    return {k: mine.get(k) for k in sorted(mine.keys() | base.keys()) if mine.get(k) != base.get(k)}


def get_profile(name: str) -> Profile:
    try:
        return PROFILES[name]
    except KeyError:
        raise ValueError(f"unknown profile {name!r}; valid: {list(PROFILES)}") from None
