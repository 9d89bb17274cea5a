"""The comparisons of the paper experiment: which arms run, on which env, with what budget.

An arm is one configuration (algorithm, settings, preset); a comparison pairs a baseline
arm with a treatment arm over the same seeds. Arms that are the same configuration are
the same runs, so the 2x2 copy-period table shares its corners with the main comparison.
"""
import dataclasses

import runs

BUDGETS = {"cartpole": 50000, "pendulum": 20000}
QUICK_BUDGETS = {"cartpole": 3000, "pendulum": 1200}


@dataclasses.dataclass(frozen=True)
class Arm:
    label: str
    algo: str
    settings: tuple = ()
    preset: str = "tcrl"


@dataclasses.dataclass(frozen=True)
class Comparison:
    name: str
    env: str
    title: str
    baseline: Arm
    treatment: Arm
    claim: str        # what the paper claims (or what the comparison asks), as the report states it
    section: str      # main | copy_period | ablation | paper_preset


DQN = Arm("DQN", "dqn")
TC_DQN = Arm("TC-DQN", "tc-dqn")
DDPG = Arm("DDPG", "ddpg")
TC_DDPG = Arm("TC-DDPG", "tc-ddpg")

# TC-DDPG's defaults differ from DDPG's in three ways; each ablation arm is DDPG with one of
# them (or TC-DDPG without its TC loss).
DDPG_TC_LOSS = Arm("DDPG + TC loss", "tc-ddpg", ("target_noise=0", "critic_target=polyak"))
DDPG_TARGET_NOISE = Arm("DDPG + target noise", "ddpg", ("target_noise=0.2",))
DDPG_HARD_COPY = Arm("DDPG + hard critic copy every 50", "ddpg", ("critic_target=hard", "target_every=50"))
TC_DDPG_NO_TC = Arm("TC-DDPG without TC loss", "ddpg", ("critic_target=hard", "target_every=50", "target_noise=0.2"))

COMPARISONS = [
    Comparison("cartpole", "cartpole", "Cart-pole: DQN against TC-DQN, tcrl's defaults", DQN, TC_DQN,
               "TC-DQN reaches the stop rule in fewer steps than DQN (the paper: p = 0.001953), and learns as "
               "steadily or more", "main"),
    Comparison("pendulum", "pendulum", "Pendulum: DDPG against TC-DDPG, tcrl's defaults", DDPG, TC_DDPG,
               "TC-DDPG earns more reward than DDPG (the paper: more above-average rewards, higher maximum "
               "and median rewards, a higher accumulated reward)", "main"),
    Comparison("copy30", "cartpole", "Cart-pole, target copy every 30 gradient steps",
               Arm("DQN, copy every 30", "dqn", ("target_every=30",)), TC_DQN,
               "with frequent copies, TC-DQN learns faster or more steadily than DQN", "copy_period"),
    Comparison("copy100", "cartpole", "Cart-pole, target copy every 100 gradient steps", DQN,
               Arm("TC-DQN, copy every 100", "tc-dqn", ("target_every=100",)),
               "with DQN's copy period, TC-DQN learns faster or more steadily than DQN", "copy_period"),
    Comparison("ablation_tc_loss", "pendulum", "DDPG + the TC loss alone", DDPG, DDPG_TC_LOSS,
               "the TC loss alone improves DDPG", "ablation"),
    Comparison("ablation_target_noise", "pendulum", "DDPG + target-action noise alone", DDPG, DDPG_TARGET_NOISE,
               "target-action noise alone improves DDPG", "ablation"),
    Comparison("ablation_hard_copy", "pendulum", "DDPG + a hard critic copy every 50 alone", DDPG, DDPG_HARD_COPY,
               "the hard critic copy alone improves DDPG", "ablation"),
    Comparison("ablation_in_context", "pendulum", "TC-DDPG with and without its TC loss", TC_DDPG_NO_TC, TC_DDPG,
               "with TC-DDPG's other settings in place, the TC loss improves it", "ablation"),
    Comparison("paper_cartpole", "cartpole", "Cart-pole with the paper preset", Arm("DQN (paper)", "dqn", (), "paper"),
               Arm("TC-DQN (paper)", "tc-dqn", (), "paper"),
               "with the paper's own settings, TC-DQN reaches the stop rule in fewer steps than DQN", "paper_preset"),
    Comparison("paper_pendulum", "pendulum", "Pendulum with the paper preset (OU noise)",
               Arm("DDPG (paper)", "ddpg", (), "paper"), Arm("TC-DDPG (paper)", "tc-ddpg", (), "paper"),
               "with OU exploration, TC-DDPG earns more reward than DDPG", "paper_preset"),
]

# The comparisons that test the TC loss with everything else equal: the headline of the
# report. The defaults comparisons (cartpole, pendulum) also change the target update
# (DQN copies every 100 gradient steps, TC-DQN every 30; TC-DDPG copies its critic hard and
# adds target noise), so they cannot say what the loss alone does.
HEADLINE = ["copy30", "copy100", "ablation_in_context"]


def spec_of(arm, env, seed, budgets, learner):
    return runs.RunSpec(env=env, algo=arm.algo, seed=seed, steps=budgets[env], settings=arm.settings,
                        preset=arm.preset, via="server", learner=learner, step_rewards=env == "pendulum")


def specs(comparisons, seeds, budgets, learner):
    """Every run the comparisons need, each once."""
    out = []
    for c in comparisons:
        for arm in (c.baseline, c.treatment):
            out += [spec_of(arm, c.env, seed, budgets, learner) for seed in seeds]
    return list(dict.fromkeys(out))
