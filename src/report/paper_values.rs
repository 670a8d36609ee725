//! The paper's Tables 1 and 2, typed in as data.
//!
//! Source: `paper/hirl-paper.tex` (ICLR 2026 submission), Table 1
//! (`tab:experiment_results_combined`, "Average cumulative rewards of HI-RL
//! variants and baselines across discrete and continuous action
//! environments", blocks "HI-RL for DQN Variants" and "HI-RL for SAC
//! Variants") and Table 2 (`tab:experiment_results_combinedPPO`, blocks
//! "HI-RL for PPO Variants" and "HI-RL for TD3 Variants"). Each cell is a mean ±
//! std as printed; the paper does not say of what. Most likely it is XuanCe's
//! "best model score" (the best evaluation during training) ± the std over
//! that evaluation's test episodes, for its seeds 123, 321, 666
//! (docs/evaluation.md section 4). The paper's MetaDrive-CYrXT PPO cell
//! prints a negative std, -38.66; it is kept as printed.
//!
//! The paper names environments the way XuanCe does ("Classic Control -
//! CartPole", "Mujoco - Hopper"); [`PaperCell::env`] maps them to our ids:
//! the Gymnasium ids of the simulators the paper ran (`CartPole-v1`,
//! `Acrobot-v1`, `LunarLander-v3`, `BipedalWalker-v3`, `CarRacing-v3`,
//! `<Name>-v5` for MuJoCo), `MetaDrive-<map>` and Gymnasium's Atari ids
//! `ALE/<Game>-v5`. Our substitute-physics tasks (`<Name>-rapier`) get no
//! paper cell: their returns are comparable only within this suite. Column names map to our algorithm ids (`HI-DQN` ->
//! `hi-dqn`, `Duel_DQN` -> `dueling-dqn`, `DDQN` -> `ddqn`, ...). PPO
//! appears in both Table 1 blocks, on different environments, so no
//! (env, algo) pair has two cells.

/// One number of the paper.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperCell {
    /// "Table 1" or "Table 2".
    pub table: &'static str,
    /// The block heading inside the table.
    pub block: &'static str,
    /// The environment as the paper names it.
    pub paper_env: &'static str,
    /// The method as the paper names it.
    pub paper_method: &'static str,
    /// Our environment id.
    pub env: &'static str,
    /// Our algorithm id.
    pub algo: &'static str,
    pub mean: f64,
    pub std: f64,
}

#[allow(clippy::too_many_arguments)]
const fn cell(
    table: &'static str,
    block: &'static str,
    paper_env: &'static str,
    paper_method: &'static str,
    env: &'static str,
    algo: &'static str,
    mean: f64,
    std: f64,
) -> PaperCell {
    PaperCell {
        table,
        block,
        paper_env,
        paper_method,
        env,
        algo,
        mean,
        std,
    }
}

/// Every cell of Tables 1 and 2, in the paper's reading order (Table 2 is
/// printed transposed: methods are its rows, environments its columns).
// One cell per line, as the paper prints it; rustfmt would split each call
// over ten lines. 3.14 below is the paper's DDPG std on Pusher, not pi.
#[rustfmt::skip]
#[allow(clippy::approx_constant)]
pub const PAPER_CELLS: &[PaperCell] = &[
    cell("Table 1", "HI-RL for DQN Variants", "Classic Control - CartPole", "HI-DQN", "CartPole-v1", "hi-dqn", 499.78, 0.22),
    cell("Table 1", "HI-RL for DQN Variants", "Classic Control - CartPole", "PPO", "CartPole-v1", "ppo", 499.17, 0.83),
    cell("Table 1", "HI-RL for DQN Variants", "Classic Control - CartPole", "DQN", "CartPole-v1", "dqn", 478.44, 21.56),
    cell("Table 1", "HI-RL for DQN Variants", "Classic Control - CartPole", "Duel_DQN", "CartPole-v1", "dueling-dqn", 440.69, 59.31),
    cell("Table 1", "HI-RL for DQN Variants", "Classic Control - CartPole", "DDQN", "CartPole-v1", "ddqn", 396.51, 103.49),
    cell("Table 1", "HI-RL for DQN Variants", "Classic Control - Acrobot", "HI-DQN", "Acrobot-v1", "hi-dqn", -80.57, 17.48),
    cell("Table 1", "HI-RL for DQN Variants", "Classic Control - Acrobot", "PPO", "Acrobot-v1", "ppo", -500.0, 0.0),
    cell("Table 1", "HI-RL for DQN Variants", "Classic Control - Acrobot", "DQN", "Acrobot-v1", "dqn", -87.19, 18.55),
    cell("Table 1", "HI-RL for DQN Variants", "Classic Control - Acrobot", "Duel_DQN", "Acrobot-v1", "dueling-dqn", -104.53, 54.19),
    cell("Table 1", "HI-RL for DQN Variants", "Classic Control - Acrobot", "DDQN", "Acrobot-v1", "ddqn", -100.77, 24.79),
    cell("Table 1", "HI-RL for DQN Variants", "Box2d - CarRacing", "HI-DQN", "CarRacing-v3", "hi-dqn", 854.66, 45.35),
    cell("Table 1", "HI-RL for DQN Variants", "Box2d - CarRacing", "PPO", "CarRacing-v3", "ppo", 189.05, 56.48),
    cell("Table 1", "HI-RL for DQN Variants", "Box2d - CarRacing", "DQN", "CarRacing-v3", "dqn", 830.78, 51.61),
    cell("Table 1", "HI-RL for DQN Variants", "Box2d - CarRacing", "Duel_DQN", "CarRacing-v3", "dueling-dqn", -13.05, 24.66),
    cell("Table 1", "HI-RL for DQN Variants", "Box2d - CarRacing", "DDQN", "CarRacing-v3", "ddqn", 766.16, 88.22),
    cell("Table 1", "HI-RL for DQN Variants", "Box2d - LunarLander", "HI-DQN", "LunarLander-v3", "hi-dqn", 232.73, 40.2),
    cell("Table 1", "HI-RL for DQN Variants", "Box2d - LunarLander", "PPO", "LunarLander-v3", "ppo", 204.95, 48.77),
    cell("Table 1", "HI-RL for DQN Variants", "Box2d - LunarLander", "DQN", "LunarLander-v3", "dqn", 52.67, 192.08),
    cell("Table 1", "HI-RL for DQN Variants", "Box2d - LunarLander", "Duel_DQN", "LunarLander-v3", "dueling-dqn", -58.97, 4.08),
    cell("Table 1", "HI-RL for DQN Variants", "Box2d - LunarLander", "DDQN", "LunarLander-v3", "ddqn", 191.79, 69.16),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - rXTSC", "HI-DQN", "MetaDrive-rXTSC", "hi-dqn", 189.22, 63.71),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - rXTSC", "PPO", "MetaDrive-rXTSC", "ppo", 156.74, 31.44),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - rXTSC", "DQN", "MetaDrive-rXTSC", "dqn", 82.05, 82.84),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - rXTSC", "Duel_DQN", "MetaDrive-rXTSC", "dueling-dqn", 39.5, 7.27),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - rXTSC", "DDQN", "MetaDrive-rXTSC", "ddqn", 185.55, 107.8),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - TOrSX", "HI-DQN", "MetaDrive-TOrSX", "hi-dqn", 159.39, 38.4),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - TOrSX", "PPO", "MetaDrive-TOrSX", "ppo", 149.97, 26.28),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - TOrSX", "DQN", "MetaDrive-TOrSX", "dqn", 101.6, 13.72),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - TOrSX", "Duel_DQN", "MetaDrive-TOrSX", "dueling-dqn", 69.16, 14.07),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - TOrSX", "DDQN", "MetaDrive-TOrSX", "ddqn", 83.77, 22.37),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - XTOC", "HI-DQN", "MetaDrive-XTOC", "hi-dqn", 303.15, 50.89),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - XTOC", "PPO", "MetaDrive-XTOC", "ppo", 293.72, 66.42),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - XTOC", "DQN", "MetaDrive-XTOC", "dqn", 170.73, 31.6),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - XTOC", "Duel_DQN", "MetaDrive-XTOC", "dueling-dqn", 67.42, 6.29),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - XTOC", "DDQN", "MetaDrive-XTOC", "ddqn", 170.73, 31.6),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - XTSC", "HI-DQN", "MetaDrive-XTSC", "hi-dqn", 233.91, 64.92),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - XTSC", "PPO", "MetaDrive-XTSC", "ppo", 191.5, 39.31),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - XTSC", "DQN", "MetaDrive-XTSC", "dqn", 215.94, 205.74),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - XTSC", "Duel_DQN", "MetaDrive-XTSC", "dueling-dqn", 63.47, 4.96),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - XTSC", "DDQN", "MetaDrive-XTSC", "ddqn", 147.71, 92.55),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - CYrXT", "HI-DQN", "MetaDrive-CYrXT", "hi-dqn", 97.99, 25.43),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - CYrXT", "PPO", "MetaDrive-CYrXT", "ppo", 97.83, -38.66),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - CYrXT", "DQN", "MetaDrive-CYrXT", "dqn", 77.23, 47.94),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - CYrXT", "Duel_DQN", "MetaDrive-CYrXT", "dueling-dqn", 9.12, 39.53),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - CYrXT", "DDQN", "MetaDrive-CYrXT", "ddqn", 75.39, 49.99),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - COrXSrT", "HI-DQN", "MetaDrive-COrXSrT", "hi-dqn", 117.9, 24.56),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - COrXSrT", "PPO", "MetaDrive-COrXSrT", "ppo", 89.27, 23.52),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - COrXSrT", "DQN", "MetaDrive-COrXSrT", "dqn", 117.18, 30.28),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - COrXSrT", "Duel_DQN", "MetaDrive-COrXSrT", "dueling-dqn", 53.01, 4.91),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - COrXSrT", "DDQN", "MetaDrive-COrXSrT", "ddqn", 29.15, 16.26),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - SrOYCtryS", "HI-DQN", "MetaDrive-SrOYCtryS", "hi-dqn", 130.27, 117.07),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - SrOYCtryS", "PPO", "MetaDrive-SrOYCtryS", "ppo", 75.38, 8.12),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - SrOYCtryS", "DQN", "MetaDrive-SrOYCtryS", "dqn", 105.01, 88.37),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - SrOYCtryS", "Duel_DQN", "MetaDrive-SrOYCtryS", "dueling-dqn", 38.9, 0.39),
    cell("Table 1", "HI-RL for DQN Variants", "MetaDrive - SrOYCtryS", "DDQN", "MetaDrive-SrOYCtryS", "ddqn", 100.72, 81.92),
    cell("Table 1", "HI-RL for SAC Variants", "Box2d - BipedalWalker", "HI-SAC", "BipedalWalker-v3", "hi-sac", 295.16, 99.64),
    cell("Table 1", "HI-RL for SAC Variants", "Box2d - BipedalWalker", "SAC", "BipedalWalker-v3", "sac", 285.71, 11.43),
    cell("Table 1", "HI-RL for SAC Variants", "Box2d - BipedalWalker", "PPO", "BipedalWalker-v3", "ppo", -17.21, 45.45),
    cell("Table 1", "HI-RL for SAC Variants", "Box2d - BipedalWalker", "DDPG", "BipedalWalker-v3", "ddpg", -34.58, 8.92),
    cell("Table 1", "HI-RL for SAC Variants", "Box2d - BipedalWalker", "A2C", "BipedalWalker-v3", "a2c", -115.66, 1.95),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - Ant", "HI-SAC", "Ant-v5", "hi-sac", 2862.15, 606.91),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - Ant", "SAC", "Ant-v5", "sac", 2386.54, 489.76),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - Ant", "PPO", "Ant-v5", "ppo", 108.47, 14.97),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - Ant", "DDPG", "Ant-v5", "ddpg", 2351.56, 147.15),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - Ant", "A2C", "Ant-v5", "a2c", 1566.19, 346.25),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - Humanoid", "HI-SAC", "Humanoid-v5", "hi-sac", 3248.46, 812.84),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - Humanoid", "SAC", "Humanoid-v5", "sac", 2090.07, 2233.68),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - Humanoid", "PPO", "Humanoid-v5", "ppo", 52.35, 0.08),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - Humanoid", "DDPG", "Humanoid-v5", "ddpg", 401.39, 84.6),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - Humanoid", "A2C", "Humanoid-v5", "a2c", 179.26, 74.62),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - HumanoidStandup", "HI-SAC", "HumanoidStandup-v5", "hi-sac", 132391.49, 606.23),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - HumanoidStandup", "SAC", "HumanoidStandup-v5", "sac", 121643.72, 25.53),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - HumanoidStandup", "PPO", "HumanoidStandup-v5", "ppo", 112603.41, 65.06),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - HumanoidStandup", "DDPG", "HumanoidStandup-v5", "ddpg", 69209.17, 14951.33),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - HumanoidStandup", "A2C", "HumanoidStandup-v5", "a2c", 80250.37, 46.46),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - Reacher", "HI-SAC", "Reacher-v5", "hi-sac", -3.96, 0.71),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - Reacher", "SAC", "Reacher-v5", "sac", -4.65, 1.77),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - Reacher", "PPO", "Reacher-v5", "ppo", -6.88, 0.08),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - Reacher", "DDPG", "Reacher-v5", "ddpg", -5.73, 0.96),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - Reacher", "A2C", "Reacher-v5", "a2c", -10.88, 0.12),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - HalfCheetah", "HI-SAC", "HalfCheetah-v5", "hi-sac", 10276.66, 2448.76),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - HalfCheetah", "SAC", "HalfCheetah-v5", "sac", 9678.01, 810.58),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - HalfCheetah", "PPO", "HalfCheetah-v5", "ppo", 7378.66, 1951.02),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - HalfCheetah", "DDPG", "HalfCheetah-v5", "ddpg", 3574.82, 2267.63),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - HalfCheetah", "A2C", "HalfCheetah-v5", "a2c", 3043.32, 388.69),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - Hopper", "HI-SAC", "Hopper-v5", "hi-sac", 3121.56, 573.84),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - Hopper", "SAC", "Hopper-v5", "sac", 2246.74, 657.82),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - Hopper", "PPO", "Hopper-v5", "ppo", 1530.17, 1869.52),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - Hopper", "DDPG", "Hopper-v5", "ddpg", 2338.46, 1075.83),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - Hopper", "A2C", "Hopper-v5", "a2c", 520.53, 25.98),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - Walker2d", "HI-SAC", "Walker2d-v5", "hi-sac", 4444.48, 292.2),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - Walker2d", "SAC", "Walker2d-v5", "sac", 3382.66, 1177.36),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - Walker2d", "PPO", "Walker2d-v5", "ppo", 992.81, 1799.2),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - Walker2d", "DDPG", "Walker2d-v5", "ddpg", 3756.6, 840.68),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - Walker2d", "A2C", "Walker2d-v5", "a2c", 733.5, 755.3),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - Pusher", "HI-SAC", "Pusher-v5", "hi-sac", -25.44, 6.16),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - Pusher", "SAC", "Pusher-v5", "sac", -31.76, 4.15),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - Pusher", "PPO", "Pusher-v5", "ppo", -36.36, 0.82),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - Pusher", "DDPG", "Pusher-v5", "ddpg", -45.5, 3.14),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - Pusher", "A2C", "Pusher-v5", "a2c", -55.29, 1.65),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - InvertedPendulum", "HI-SAC", "InvertedPendulum-v5", "hi-sac", 998.13, 1.87),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - InvertedPendulum", "SAC", "InvertedPendulum-v5", "sac", 860.78, 590.78),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - InvertedPendulum", "PPO", "InvertedPendulum-v5", "ppo", 609.51, 4.51),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - InvertedPendulum", "DDPG", "InvertedPendulum-v5", "ddpg", 973.82, 26.18),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - InvertedPendulum", "A2C", "InvertedPendulum-v5", "a2c", 991.25, 116.64),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - InvertedDoublePendulum", "HI-SAC", "InvertedDoublePendulum-v5", "hi-sac", 9247.71, 103.3),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - InvertedDoublePendulum", "SAC", "InvertedDoublePendulum-v5", "sac", 8703.18, 644.18),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - InvertedDoublePendulum", "PPO", "InvertedDoublePendulum-v5", "ppo", 126.87, 56.87),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - InvertedDoublePendulum", "DDPG", "InvertedDoublePendulum-v5", "ddpg", 6444.11, 3857.15),
    cell("Table 1", "HI-RL for SAC Variants", "Mujoco - InvertedDoublePendulum", "A2C", "InvertedDoublePendulum-v5", "a2c", 7981.28, 1365.03),
    cell("Table 2", "HI-RL for PPO Variants", "Atari - AirRaid", "PPO", "ALE/AirRaid-v5", "ppo", 7210.01, 1594.32),
    cell("Table 2", "HI-RL for PPO Variants", "Atari - Amidar", "PPO", "ALE/Amidar-v5", "ppo", 917.56, 65.08),
    cell("Table 2", "HI-RL for PPO Variants", "Atari - Asteroids", "PPO", "ALE/Asteroids-v5", "ppo", 4190.79, 928.38),
    cell("Table 2", "HI-RL for PPO Variants", "Atari - Centipede", "PPO", "ALE/Centipede-v5", "ppo", 4792.76, 1244.33),
    cell("Table 2", "HI-RL for PPO Variants", "Atari - Zaxxon", "PPO", "ALE/Zaxxon-v5", "ppo", 15690.27, 3486.71),
    cell("Table 2", "HI-RL for PPO Variants", "Atari - AirRaid", "HI-PPO", "ALE/AirRaid-v5", "hi-ppo", 9659.79, 2333.36),
    cell("Table 2", "HI-RL for PPO Variants", "Atari - Amidar", "HI-PPO", "ALE/Amidar-v5", "hi-ppo", 2302.55, 627.01),
    cell("Table 2", "HI-RL for PPO Variants", "Atari - Asteroids", "HI-PPO", "ALE/Asteroids-v5", "hi-ppo", 4419.23, 1404.85),
    cell("Table 2", "HI-RL for PPO Variants", "Atari - Centipede", "HI-PPO", "ALE/Centipede-v5", "hi-ppo", 6002.09, 1495.15),
    cell("Table 2", "HI-RL for PPO Variants", "Atari - Zaxxon", "HI-PPO", "ALE/Zaxxon-v5", "hi-ppo", 16663.71, 5093.18),
    cell("Table 2", "HI-RL for TD3 Variants", "Box2d - BipedalWalker", "TD3", "BipedalWalker-v3", "td3", 276.03, 42.42),
    cell("Table 2", "HI-RL for TD3 Variants", "Mujoco - Ant", "TD3", "Ant-v5", "td3", 5634.15, 620.63),
    cell("Table 2", "HI-RL for TD3 Variants", "Mujoco - Swimmer", "TD3", "Swimmer-v5", "td3", 50.5, 1.45),
    cell("Table 2", "HI-RL for TD3 Variants", "Mujoco - HalfCheetah", "TD3", "HalfCheetah-v5", "td3", 13194.89, 755.84),
    cell("Table 2", "HI-RL for TD3 Variants", "Mujoco - Walker2d", "TD3", "Walker2d-v5", "td3", 4565.46, 147.63),
    cell("Table 2", "HI-RL for TD3 Variants", "Box2d - BipedalWalker", "HI-TD3", "BipedalWalker-v3", "hi-td3", 291.86, 23.45),
    cell("Table 2", "HI-RL for TD3 Variants", "Mujoco - Ant", "HI-TD3", "Ant-v5", "hi-td3", 6358.9, 420.75),
    cell("Table 2", "HI-RL for TD3 Variants", "Mujoco - Swimmer", "HI-TD3", "Swimmer-v5", "hi-td3", 132.89, 1.99),
    cell("Table 2", "HI-RL for TD3 Variants", "Mujoco - HalfCheetah", "HI-TD3", "HalfCheetah-v5", "hi-td3", 13706.98, 399.64),
    cell("Table 2", "HI-RL for TD3 Variants", "Mujoco - Walker2d", "HI-TD3", "Walker2d-v5", "hi-td3", 6194.91, 319.83),
];

/// The paper's cell for (env, algo) in our ids, if it has one. A native
/// rebuild of a paper simulator shares its Gymnasium id's cells
/// (`CarRacing-box2d` is CarRacing-v3 on the same Box2D).
pub fn lookup(env: &str, algo: &str) -> Option<&'static PaperCell> {
    let env = if env == crate::env::car_racing::ID_DISCRETE {
        "CarRacing-v3"
    } else {
        env
    };
    PAPER_CELLS.iter().find(|c| c.env == env && c.algo == algo)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_are_unique_and_counted() {
        // Table 1: 11 + 11 environments x 5 methods; Table 2: 5 + 5 x 2.
        assert_eq!(PAPER_CELLS.len(), 130);
        for (i, a) in PAPER_CELLS.iter().enumerate() {
            for b in &PAPER_CELLS[i + 1..] {
                assert!(
                    !(a.env == b.env && a.algo == b.algo),
                    "{} {}",
                    a.env,
                    a.algo
                );
            }
        }
    }

    #[test]
    fn spot_checks() {
        assert_eq!(
            lookup("CarRacing-box2d", "hi-dqn"),
            lookup("CarRacing-v3", "hi-dqn")
        );
        assert!(lookup("CarRacing-box2d", "hi-dqn").is_some());
        let c = lookup("Hopper-v5", "hi-sac").unwrap();
        assert_eq!((c.mean, c.std, c.table), (3121.56, 573.84, "Table 1"));
        let c = lookup("Swimmer-v5", "td3").unwrap();
        assert_eq!((c.mean, c.std, c.table), (50.50, 1.45, "Table 2"));
        let c = lookup("Acrobot-v1", "dqn").unwrap();
        assert_eq!((c.mean, c.std), (-87.19, 18.55));
    }
}
