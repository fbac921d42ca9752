"""The whole training loop, the same task and hyperparameters: Stable-Baselines3 + HER against Cairn's vanilla HER.

    python crates/cairn-py/bench/sb3_vs_cairn.py --side cairn --algo ddpg --seed 11 --epochs 20 --out runs/sb3-vs-cairn
    python crates/cairn-py/bench/sb3_vs_cairn.py --side sb3   --algo ddpg --seed 11 --epochs 20 --out runs/sb3-vs-cairn
    python crates/cairn-py/bench/sb3_vs_cairn.py --side cairn --algo ddpg --seed 11 --label sb3-like \
        --set her.terminal_on_success=false --set ddpg.learner.clip_target=false     # Cairn without its two departures
    python crates/cairn-py/bench/sb3_vs_cairn.py --side sb3 --algo ddpg --seed 11 --reference --label sb3-reference
                                                           # SB3 given the reference's two departures
    python crates/cairn-py/bench/sb3_vs_cairn.py --side sb3 --algo sac --seed 11 --task chest-pick \
        --config docs/results/fast/chest-pick__sac__vanilla__11 --out runs/sb3-vs-cairn   # the ChestPick baseline check

`--side cairn` trains Cairn's vanilla (the `fast` profile) through `cairn_rl.train` and writes its run directory;
`--side sb3` reads that run's resolved `config.toml` and sets SB3 up from it, so both sides share every number:

| Cairn (`config.toml`) | SB3 |
|---|---|
| DDPG, 2 critics, min of the two | TD3 with `policy_delay=1`, `target_policy_noise=0` (no smoothing): DDPG with twin critics (the actor follows the smaller of the two in Cairn, the first in TD3) |
| SAC, learned temperature from 1.0 | SAC, `ent_coef="auto_1.0"` |
| `hidden`, `learning_rate`, `gamma`, `polyak` | `net_arch` (actor and critics), `learning_rate`, `gamma`, `tau` |
| `schedule.batch_size`, `warmup_transitions` | `batch_size`, `learning_starts` |
| `schedule.updates_per_episode` (10) | `train_freq=(1, "episode")`, `gradient_steps=10` |
| `schedule.lockstep` (16 episodes collected together, then 160 updates) | not mapped by default: SB3 collects one episode, then makes its 10 updates; `--lockstep 16` steps 16 envs together for an episode, then makes 160 (`train_freq=(steps, "step")`, `gradient_steps=160`) |
| `her.capacity` rows, `future`, k = 4 | `buffer_size`, `HerReplayBuffer(n_sampled_goal=4, "future")` |
| epsilon-Gaussian exploration (epsilon, sigma) | Gaussian action noise `sigma`, and a uniform random action with probability `epsilon` |
| input normalisers (clip 5, std at least 0.01): the observation's, and one for goals fed achieved goals only | `VecNormalize` of `observation` and `achieved_goal`, `clip_obs=5`, `epsilon=0.01**2`, rewards not normalised; desired goals go through the achieved goals' statistics (`cairn_rl.sb3.GoalVecNormalize`) |
| a test of `test_episodes` episodes after every epoch, a success when the goal holds on `success_hold_steps` steps | the same: deterministic actions on the final goal, after every `16 x cycles_per_epoch` episodes, the same count of steps (before 2026-12-17 23:00: success at the last step, stricter) |

Why `GoalVecNormalize`: ChestPush's desired goal is the same in every episode (the block in the chest), so a plain
`VecNormalize` of `desired_goal` has zero variance, and every hindsight goal (an achieved goal) is normalised to
thousands and clipped to +-5: SB3 then never learns (measured: 0.00 on all 20 epochs of seed 11). Cairn's learners
normalise goals with the achieved goals' statistics for that reason (`cairn_agents::Learner::observe_episode`).

Left as each library has it: Cairn, as the paper's reference, treats a reached goal as terminal for bootstrapping and
clips its critics' targets to the reachable range, and updates SAC's actor every second update; SB3 does none of
these. `--reference` gives SB3 the first two (`cairn_rl.sb3.TerminalOnSuccessHerReplayBuffer` and
`clip_targets`), to see whether they are what separates the two libraries.

Output: `OUT/sb3__TASK__ALGO__vanilla__SEED.csv` (`OUT/LABEL/...` with `--reference` or `--lockstep`): episodes,
success and wall seconds at each test, from 2026-12-17 23:35 the success of SB3's last 100 training episodes, and
with `--subgoal-tests` Cairn's chained test of each subgoal, `chained_success_K` as in `metrics.csv` (how far the
policy gets: does SB3 open ChestPush's door?; they add that many tests of `test_episodes`); wall time excludes nothing, tests included, as
Cairn's `metrics.csv` counts it. Beside it `sb3__...zip`, SB3's last model, and `sb3__...normalize.pkl`, its input normaliser (`GoalVecNormalize.load(path, venv)`).
"""

from __future__ import annotations

import argparse
import csv
import os
import time
import tomllib
from pathlib import Path

import gymnasium as gym
import numpy as np

import cairn_rl


def out_dir(args) -> Path:
    """Where a side's files go: OUT, or OUT/LABEL for a variant (Cairn with `--set`, SB3 with any option of the
    group "SB3 set up closer to Cairn": set up closer to the other library, to explain a gap)."""
    variant = args.set if args.side == "cairn" else args.sb3_variant
    return Path(args.out) / args.label if variant else Path(args.out)


def cairn_side(args) -> Path:
    out = out_dir(args)
    existing = out / f"{args.task}__{args.algo}__vanilla__{args.seed}"
    if (existing / "config.toml").is_file():  # killed or stopped before: continue it (same metrics as uninterrupted)
        return cairn_rl.resume(existing, args.epochs, quiet=False).dir
    run = cairn_rl.train(
        args.task, args.algo, "vanilla", args.seed, "fast", out, epochs=args.epochs, overrides=args.set, quiet=False
    )
    return run.dir


def sb3_side(args) -> Path:
    import torch
    from stable_baselines3 import SAC, TD3, HerReplayBuffer
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.noise import NormalActionNoise
    from stable_baselines3.common.vec_env import DummyVecEnv

    from cairn_rl.sb3 import GoalVecNormalize, TerminalOnSuccessHerReplayBuffer, clip_targets

    torch.set_num_threads(1)
    name = f"{args.task}__{args.algo}__vanilla__{args.seed}"
    out = out_dir(args)
    out.mkdir(parents=True, exist_ok=True)
    run_dir = Path(args.config) if args.config else Path(args.out) / name
    config = tomllib.loads((run_dir / "config.toml").read_text())
    epochs = args.epochs if args.epochs is not None else config["run"]["epochs"]
    schedule, her, learner = config["schedule"], config["her"], config[args.algo]["learner"]
    exploration = config["exploration"]
    gym_id = next(t["id"] for t in cairn_rl.tasks() if t["name"] == args.task)
    lockstep = args.lockstep
    env = GoalVecNormalize(
        DummyVecEnv([lambda: gym.make(gym_id)] * lockstep), norm_obs=True, norm_reward=False,
        clip_obs=learner["normalizer_clip"],
        norm_obs_keys=["observation", "achieved_goal"], epsilon=learner["normalizer_epsilon"] ** 2,
    )
    env.seed(args.seed)
    steps = gym.spec(gym_id).max_episode_steps
    common = dict(
        replay_buffer_class=TerminalOnSuccessHerReplayBuffer if args.reference else HerReplayBuffer,
        replay_buffer_kwargs=dict(n_sampled_goal=her["k"], goal_selection_strategy=her["strategy"]),
        policy_kwargs=policy_options(args, learner["hidden"]),
        learning_rate=learner["learning_rate"], gamma=learner["gamma"], tau=learner["polyak"],
        batch_size=schedule["batch_size"], learning_starts=schedule["warmup_transitions"],
        buffer_size=her["capacity"], **collection(lockstep, steps, schedule["updates_per_episode"]),
        seed=args.seed, device="cpu", verbose=0,
    )
    actions = env.action_space.shape[0]
    if args.algo == "ddpg":
        class EpsilonTD3(TD3):
            """TD3 whose behaviour action is uniform with probability epsilon (Cairn's epsilon-Gaussian)."""

            def _sample_action(self, learning_starts, action_noise=None, n_envs=1):
                action, buffer_action = super()._sample_action(learning_starts, action_noise, n_envs)
                if self.num_timesteps >= learning_starts:
                    # One draw per env (with one env, the same random stream as a single draw).
                    uniform = np.random.random(n_envs) < exploration["epsilon"]
                    if uniform.any():
                        buffer_action = buffer_action.copy()
                        buffer_action[uniform] = np.random.uniform(-1, 1, size=(uniform.sum(), actions))
                        action = self.policy.unscale_action(buffer_action)
                return action, buffer_action

        noise = NormalActionNoise(np.zeros(actions), exploration["sigma"] * np.ones(actions))
        model = EpsilonTD3("MultiInputPolicy", env, action_noise=noise, policy_delay=1, target_policy_noise=0.0,
                           target_noise_clip=0.0, **common)
    else:
        model = SAC("MultiInputPolicy", env, ent_coef=f"auto_{config['sac']['initial_temperature']}", **common)
    if args.cairn_init:
        cairn_init(model)
    if args.actor_on_min:
        actor_on_smallest_critic(model)
    if args.reference:
        clip_targets(model)

    epoch_episodes = 16 * schedule["cycles_per_epoch"]
    start = time.perf_counter()
    # Written after every test, so a run stopped early (a session's end) keeps the tests it made; the finished file
    # is renamed to OUT/sb3__NAME.csv, which is what marks the run done.
    partial = out / f"sb3__{name}.partial.csv"
    with partial.open("w", newline="") as file:
        subgoals = len(gym.make(gym_id).unwrapped.subgoal_names) if args.subgoal_tests else 0
        csv.writer(file).writerow(["episodes", "final_success", "wall_seconds", "train_success",
                                   *(f"chained_success_{k}" for k in range(subgoals))])

    class Tests(BaseCallback):
        def _on_step(self):
            episodes = self.num_timesteps // steps
            if self.num_timesteps % steps == 0 and episodes % epoch_episodes == 0:
                test_seed, hold = args.seed + episodes, schedule["success_hold_steps"]
                success = test(model, env, gym_id, schedule["test_episodes"], test_seed, hold)
                chained = [chained_test(model, env, gym_id, k, schedule["test_episodes"], test_seed, hold)
                           for k in range(subgoals)]
                wall = time.perf_counter() - start
                # SB3's own record of its last 100 training episodes' success (exploring): does it ever get there?
                train = float(np.mean(model.ep_success_buffer)) if model.ep_success_buffer else 0.0
                with partial.open("a", newline="") as file:
                    csv.writer(file).writerow([episodes, success, wall, train, *chained])
                print(f"sb3 {name}: {episodes} episodes, success {success:.3f} (training {train:.2f}), chained "
                      f"{' '.join(f'{c:.2f}' for c in chained)}, {wall:.0f} s", flush=True)
            return True

    model.learn(total_timesteps=epochs * epoch_episodes * steps, callback=Tests())
    model.save(out / f"sb3__{name}.zip")  # the last policy (and critics), for a look at what it learned
    env.save(out / f"sb3__{name}.normalize.pkl")  # and its input normaliser's statistics, without which it cannot act
    done = out / f"sb3__{name}.csv"
    partial.replace(done)
    return done


def policy_options(args, hidden) -> dict:
    """SB3's `policy_kwargs`: Cairn's layer sizes; with `--critics`, the number of critics (SB3's default 2, the
    target the smallest, the actor on the first); with `--adam-epsilon`, Adam's epsilon; with `--goal-inputs`, the
    networks see the observation and the desired goal only, as Cairn's do (SB3's `MultiInputPolicy` also feeds
    them the achieved goal)."""
    options = dict(net_arch=list(hidden))
    if args.critics is not None:
        options["n_critics"] = args.critics
    if args.adam_epsilon is not None:
        options["optimizer_kwargs"] = dict(eps=args.adam_epsilon)
    if args.goal_inputs:
        options["features_extractor_class"] = observation_and_goal()
    return options


def observation_and_goal():
    """An SB3 features extractor class (made here, so that `--side cairn` never imports torch)."""
    import torch
    from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

    class ObservationAndGoal(BaseFeaturesExtractor):
        """The observation and the desired goal, concatenated in that order (Cairn's learner input), without the
        achieved goal."""

        def __init__(self, observation_space):
            dims = [int(np.prod(observation_space[key].shape)) for key in ("observation", "desired_goal")]
            super().__init__(observation_space, features_dim=sum(dims))

        def forward(self, observations):
            return torch.cat([observations["observation"].flatten(1), observations["desired_goal"].flatten(1)], 1)

    return ObservationAndGoal


def actor_on_smallest_critic(model) -> None:
    """Makes a TD3 model's actor follow the smallest of its critics, as Cairn's DDPG does, instead of the first
    (TD3's `q1_forward`, which its `train` calls for the actor's loss and nothing else)."""
    import torch

    critic = model.critic
    critic.q1_forward = lambda obs, actions: torch.min(torch.cat(critic(obs, actions), dim=1), dim=1, keepdim=True)[0]


def cairn_init(model) -> None:
    """Initialises an SB3 TD3 / SAC model's networks as Cairn's `Mlp` does (`cairn_agents::MlpConfig::init`):
    orthogonal weights with gain sqrt(2) on the hidden layers and 1 on the output layer, zero biases (PyTorch's
    default, which SB3 keeps for off-policy models, draws weights and biases uniformly in +-1 / sqrt(fan_in)); the
    target networks are then copied from the online ones. SAC's actor has two output layers (mean and log-std), one
    output layer of twice the width in Cairn: each gets gain 1."""
    import torch

    def init(layers: list) -> None:
        linears = [layer for layer in layers if isinstance(layer, torch.nn.Linear)]
        for i, linear in enumerate(linears):
            torch.nn.init.orthogonal_(linear.weight, gain=1.0 if i == len(linears) - 1 else np.sqrt(2.0))
            torch.nn.init.zeros_(linear.bias)

    with torch.no_grad():
        actor = model.actor
        if hasattr(actor, "latent_pi"):  # SAC: a trunk, then the mean and log-std heads
            init([*actor.latent_pi, actor.mu])
            init([actor.log_std])  # an output layer: gain 1
        else:
            init(list(actor.mu))
        for q in model.critic.q_networks:
            init(list(q))
    if hasattr(model, "actor_target"):
        model.actor_target.load_state_dict(model.actor.state_dict())
    model.critic_target.load_state_dict(model.critic.state_dict())


def collection(lockstep: int, steps: int, updates_per_episode: int) -> dict:
    """SB3's rollout schedule: one episode then `updates_per_episode` updates (SB3's usual), or with `lockstep` N,
    N envs stepped together for one episode each, then N x `updates_per_episode` updates (Cairn's
    `schedule.lockstep`)."""
    if lockstep == 1:
        return dict(train_freq=(1, "episode"), gradient_steps=updates_per_episode)
    return dict(train_freq=(steps, "step"), gradient_steps=lockstep * updates_per_episode)


def test(model, train_env, gym_id: str, episodes: int, seed: int, hold: int) -> float:
    """Deterministic success on the final goal, observations normalised by the training env's statistics. An
    episode succeeds as in Cairn's tests (`schedule.success_hold_steps`): its goal held on at least `hold` steps, or
    reached once in an env that ends on success."""
    env = gym.make(gym_id)
    needed = 1 if env.unwrapped.terminates_on_success else hold
    successes = 0
    for i in range(episodes):
        obs, _ = env.reset(seed=seed * 1000 + i)
        done, hits = False, 0
        while not done:
            action, _ = model.predict(train_env.normalize_obs(obs), deterministic=True)
            obs, _, terminated, truncated, info = env.step(action)
            hits += bool(info.get("is_success"))
            done = terminated or truncated
        successes += hits >= needed
    return successes / episodes


def chained_test(model, train_env, gym_id: str, up_to: int, episodes: int, seed: int, hold: int) -> float:
    """Cairn's chained test of subgoal `up_to` (`chained_success_K` in its `metrics.csv`): from the reset state the
    policy is given subgoals 0, 1, ... of the task's decomposition in order, each recomputed in every state and
    handed over when reached (at most one switch a step), never past `up_to`; an episode succeeds when subgoal
    `up_to` holds on `hold` steps while it is pursued. Says how far a vanilla policy gets (ChestPush's door)."""
    env = gym.make(gym_id)
    task = env.unwrapped
    needed = 1 if task.terminates_on_success else hold
    reached = lambda obs, goal: task.compute_reward(obs["achieved_goal"], goal, None) == 0  # noqa: E731
    successes = 0
    for i in range(episodes):
        obs, _ = env.reset(seed=seed * 1000 + i)
        current, done, hits = 0, False, 0
        goal = task.subgoal(0, obs)
        while not done:
            action, _ = model.predict(train_env.normalize_obs(dict(obs, desired_goal=goal)), deterministic=True)
            obs, _, terminated, truncated, _ = env.step(action)
            goal = task.subgoal(current, obs)
            if current < up_to and reached(obs, goal):
                current += 1
                goal = task.subgoal(current, obs)
            if current == up_to:
                hits += bool(reached(obs, goal))
            done = terminated or truncated
        successes += hits >= needed
    return successes / episodes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--side", choices=["cairn", "sb3"], required=True)
    parser.add_argument("--algo", choices=["ddpg", "sac"], required=True)
    parser.add_argument("--task", default="chest-push")
    parser.add_argument("--seed", type=int, default=11)
    parser.add_argument("--epochs", type=int, default=None,
                        help="epochs of 320 episodes (default: the profile's budget for the task; SB3: the Cairn run's)")
    parser.add_argument("--config", default=None, metavar="RUN_DIR",
                        help="SB3 side: the Cairn run whose config.toml sets SB3 up (default: OUT/TASK__ALGO__vanilla__SEED)")
    parser.add_argument("--out", default="runs/sb3-vs-cairn")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="Cairn side only: a `cairn train --set` override (e.g. her.terminal_on_success=false)")
    group = parser.add_argument_group("SB3 set up closer to Cairn", "SB3 side only; a run with any of these goes to "
                                      "OUT/LABEL")
    closer = []  # the group's options, to tell a variant run

    def closer_option(*names, **options):
        closer.append(group.add_argument(*names, **options))

    closer_option("--reference", action="store_true",
                        help="add the paper reference's two departures from SB3 (a reached goal is "
                             "terminal; critic targets clipped to the return's range)")
    closer_option("--lockstep", type=int, default=1, metavar="N",
                        help="step N envs together for an episode, then make N x updates_per_episode "
                             "updates, as Cairn's `schedule.lockstep` (default 1: SB3's one episode at a time)")
    closer_option("--cairn-init", action="store_true",
                        help="initialise the networks as Cairn does (orthogonal, gain sqrt 2; zero "
                             "biases) instead of PyTorch's default")
    closer_option("--critics", type=int, default=None, metavar="N",
                        help="critics (SB3's default 2); 1 with Cairn's `--set ddpg.critics=1` gives "
                             "both sides one critic, so that neither takes a smallest of two")
    closer_option("--actor-on-min", action="store_true",
                        help="DDPG: the actor follows the smallest of the critics, as Cairn's, not "
                             "the first, as TD3's")
    closer_option("--adam-epsilon", type=float, default=None, metavar="EPS",
                        help="Adam's epsilon (PyTorch's default 1e-8; Cairn's, burn's, 1e-5)")
    closer_option("--goal-inputs", action="store_true",
                        help="the networks see the observation and the desired goal, not the achieved "
                             "goal (as Cairn's)")
    parser.add_argument("--subgoal-tests", action="store_true",
                        help="SB3 side only: also run Cairn's chained test of each subgoal after every epoch")
    parser.add_argument("--label", default="variant",
                        help="the folder under OUT of a variant run (`--set` on Cairn's side, the group above on SB3's)")
    args = parser.parse_args()
    args.sb3_variant = any(getattr(args, option.dest) != option.default for option in closer)
    if args.lockstep < 1:
        parser.error(f"--lockstep must be at least 1, got {args.lockstep}")
    if args.side == "cairn" and args.sb3_variant:
        parser.error("the options of \"SB3 set up closer to Cairn\" are for the SB3 side; Cairn's side takes "
                     "`--set KEY=VALUE` (e.g. `--set schedule.lockstep=1`)")
    os.environ.setdefault("RAYON_NUM_THREADS", "1")
    print(cairn_side(args) if args.side == "cairn" else sb3_side(args))


if __name__ == "__main__":
    main()
