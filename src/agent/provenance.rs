//! Where each default hyperparameter comes from: XuanCe 1.4.4's config file
//! for the algorithm (the paper's code base, tag 1.4.4, commit 2e3f206c),
//! the authors' fork for the HI keys, or this suite, and every remaining
//! deviation from XuanCe with its reason. `hirl list --algo NAME` prints it
//! beside each default; tests/xuance_defaults.rs checks the values against a
//! table transcribed from the config files.

/// The origin of one default.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Origin {
    /// The value of this key of the algorithm's XuanCe config file.
    XuanCe(&'static str),
    /// Computed from XuanCe's config or learner (how).
    XuanCeDerived(&'static str),
    /// The authors' HI-RL code (docs/method.md §3.11).
    Authors(&'static str),
    /// This suite's own choice where XuanCe has no such setting.
    Suite(&'static str),
    /// Differs from XuanCe's config file, with the reason.
    Deviation(&'static str),
}

/// The XuanCe 1.4.4 config file (under `xuance/configs/`) an algorithm's
/// defaults are transcribed from (its registry row's; an HI algorithm's is
/// its baseline's).
#[must_use]
pub fn config_file(algo: &str) -> Option<&'static str> {
    super::algorithm(algo).ok().map(|a| a.config_file())
}

use Origin::{Authors, Deviation, Suite, XuanCe, XuanCeDerived};

const ADAM_EPS: Origin =
    XuanCeDerived("torch.optim.Adam(eps=1e-5) in XuanCe's DQN, PPO and A2C learners");
const ADAM_EPS_OFF: Origin = Deviation(
    "XuanCe's SAC, TD3 and DDPG learners build torch.optim.Adam with its default eps = 1e-8; 1e-5 is kept as the default so that the committed Pendulum and table2-td3 rows stay reproducible; table1-continuous's MuJoCo and BipedalWalker-v3 rows set 1e-8",
);
const NORM_OBS: Origin = XuanCeDerived(
    "use_obsnorm (same switch, different arithmetic), computed as SB3's VecNormalize does, (x - mean) / sqrt(var + 1e-8) with statistics from training steps only; XuanCe divides by std + 1e-8 and also updates the statistics during its test episodes",
);
const NORM_REWARD: Origin = XuanCeDerived(
    "use_rewnorm (same switch, different arithmetic), computed as SB3's VecNormalize does (the running discounted return updates the statistics at every step); XuanCe adds one sample per finished episode and clips the return std to [0.1, 100] before dividing",
);
const ADV_NORM_SCOPE: Origin = Deviation(
    "XuanCe 1.4.4 (and the authors' 1.1.1 fork) normalises each minibatch's advantages in DummyOnPolicyBuffer.sample (\"minibatch\"); the default takes the whole rollout's mean and std, as the committed discrete, ablation, Atari, CarRacing and MetaDrive rows ran; table1-continuous's MuJoCo and BipedalWalker-v3 rows set \"minibatch\"",
);
const INIT_LOG_STD: Origin = Deviation(
    "Gaussian heads only (continuous actions): log std starts at 0; XuanCe's Gaussian_AC starts it at -1 (table1-continuous's MuJoCo and BipedalWalker-v3 rows set -1)",
);
const MEAN_ACTIVATION: Origin = Deviation(
    "Gaussian heads only: the actor's output is the mean (SB3's), kept so that the committed Pendulum rows reproduce; XuanCe's activation_action tanh squashes it into [-1, 1] (\"tanh\" here; the env gets the sample mapped onto the bounds, DESIGN.md section 3.10), and table1-continuous's MuJoCo and BipedalWalker-v3 rows set \"tanh\"",
);
const CLIP_ACTIONS: Origin = Deviation(
    "Gaussian heads only: sampled actions are clipped to the bounds before the env gets them (SB3's), kept so that the committed Pendulum rows reproduce; XuanCe passes them as sampled (MuJoCo clamps the controls, Gymnasium's control cost takes the unclipped action), and table1-continuous's MuJoCo and BipedalWalker-v3 rows set false",
);
const WARMUP_UNIFORM: Origin = XuanCeDerived(
    "start_training (same count, different actions): before it XuanCe already acts with its policy (SAC sampling, TD3 and DDPG with noise); here the first learning_starts env steps act uniformly at random (SB3's and the TD3 paper's warm-up)",
);
const ONE_STEP: Origin =
    XuanCeDerived("one gradient step per loop iteration (XuanCe's off-policy runner)");
const NO_CLIP: Origin = XuanCeDerived("use_grad_clip: False (0 = no clipping)");
const CONCEPTS_OWN: Origin = Deviation(
    "concepts fitted on the agent's own warm-up states; the authors fitted K-means on 10,000 states of a pretrained policy (ablation-warmstart runs that)",
);
const CNN_ATARI: Origin = XuanCeDerived(
    "pixels only: ppo/atari.yaml filters, kernels, strides (AC_CNN_Atari); the Atari and CarRacing task presets set the rest",
);
const CNN_CARRACING: Origin = XuanCeDerived(
    "pixels only: filters [16, 16, 32], kernels [8, 4, 3], strides [4, 2, 1] of dqn/box2d/CarRacing-v3.yaml",
);
const CONCEPTS_STANDARDISED: Origin = Suite(
    "K-means on standardised states for vector observations (the authors' code does not say); their pixel runs cluster raw frames (the CarRacing preset sets false)",
);
const CONCEPTS_PRECISION: Origin = Suite(
    "f64 K-means (linfa) for vector observations; the Atari and CarRacing presets fit in f32 on the frames in place (the authors' scikit-learn precision is not recorded)",
);
const CONCEPTS_RAW: Origin = Suite(
    "false: the authors' concepts cluster raw observations; true (pixels only) clusters the network's features, an option of this suite",
);
const BELIEF_PLAIN: Origin = Suite("the paper's belief has no pseudo-count and no forgetting");

/// (family, key, origin); the algorithm-specific rows of [`origin`] come first.
static ROWS: &[(&str, &str, Origin)] = &[
    // DQN family (dqn, ddqn, dueling-dqn, hi-dqn).
    ("dqn", "net_arch", XuanCeDerived("representation_hidden_size [128] then q_hidden_size [128]")),
    ("dqn", "activation", XuanCe("activation")),
    ("dqn", "n_envs", XuanCe("parallels")),
    ("dqn", "learning_rate", XuanCe("learning_rate")),
    ("dqn", "adam_eps", ADAM_EPS),
    ("dqn", "gamma", XuanCe("gamma")),
    ("dqn", "buffer_size", XuanCe("buffer_size")),
    ("dqn", "batch_size", XuanCe("batch_size")),
    ("dqn", "exploration_initial_eps", XuanCe("start_greedy")),
    ("dqn", "exploration_final_eps", XuanCe("end_greedy")),
    ("dqn", "exploration_fraction", XuanCeDerived("decay_step_greedy / parallels env steps, as a fraction of running_steps")),
    ("dqn", "target_update_interval", XuanCe("sync_frequency")),
    ("dqn", "learning_starts", XuanCe("start_training")),
    ("dqn", "train_freq", XuanCe("training_frequency")),
    ("dqn", "gradient_steps", ONE_STEP),
    ("dqn", "max_grad_norm", NO_CLIP),
    ("dqn", "cnn_filters", CNN_CARRACING),
    ("dqn", "cnn_kernels", CNN_CARRACING),
    ("dqn", "cnn_strides", CNN_CARRACING),
    ("dqn", "cnn_paddings", XuanCeDerived("pixels only: Basic_CNN's padding (kernel - stride) // 2 (xuance/torch/utils/layers.py cnn_block)")),
    ("dqn", "cnn_pool", XuanCeDerived("pixels only: Basic_CNN ends in AdaptiveMaxPool2d((1, 1)) (xuance/torch/representations/cnn.py)")),
    ("dqn", "cnn_input_scale", XuanCeDerived("pixels only: Basic_CNN divides the observation by 255")),
    ("dqn", "cnn_init_gain", XuanCeDerived("pixels only: cnn_block initialises with the agent's nn.init.orthogonal_ (gain 1)")),
    ("dqn", "n_concepts", Authors("K = 10 (n_clusters in the authors' configs)")),
    ("dqn", "concept_warmup", CONCEPTS_OWN),
    ("dqn", "concept_standardise", CONCEPTS_STANDARDISED),
    ("dqn", "concept_precision", CONCEPTS_PRECISION),
    ("dqn", "concept_features", CONCEPTS_RAW),
    ("dqn", "pseudo_count", BELIEF_PLAIN),
    ("dqn", "forgetting", BELIEF_PLAIN),
    ("dqn", "smoothing", Authors("clipped (top-k) softmax of Q_target")),
    ("dqn", "top_k", Authors("k = 2 on classic control and Box2D")),
    ("dqn", "inv_temp_start", Authors("tau = min(0.1 + 1e-4 t, 10)")),
    ("dqn", "inv_temp_slope", Authors("tau = min(0.1 + 1e-4 t, 10)")),
    ("dqn", "inv_temp_max", Authors("tau = min(0.1 + 1e-4 t, 10)")),
    ("dqn", "beta_start", Authors("beta = min(t / 199000, 0.25), t in learner updates")),
    ("dqn", "beta_end", Authors("beta = min(t / 199000, 0.25), t in learner updates")),
    ("dqn", "beta_steps", Authors("beta reaches 0.25 after 0.25 * 199000 updates")),
    // PPO family (ppo, hi-ppo).
    ("ppo", "rep_arch", XuanCe("representation_hidden_size")),
    ("ppo", "net_arch", XuanCe("actor_hidden_size")),
    ("ppo", "critic_arch", XuanCe("critic_hidden_size")),
    ("ppo", "activation", XuanCe("activation")),
    ("ppo", "n_envs", XuanCe("parallels")),
    ("ppo", "n_steps", XuanCe("horizon_size")),
    ("ppo", "n_epochs", XuanCe("n_epochs")),
    ("ppo", "batch_size", XuanCeDerived("parallels * horizon_size / n_minibatch")),
    ("ppo", "learning_rate", XuanCe("learning_rate")),
    ("ppo", "adam_eps", ADAM_EPS),
    ("ppo", "linear_decay", XuanCeDerived("no learning-rate decay in XuanCe 1.4.4 (the authors' fork decays)")),
    ("ppo", "gamma", XuanCe("gamma")),
    ("ppo", "gae_lambda", XuanCe("gae_lambda")),
    ("ppo", "clip_range", XuanCe("clip_range")),
    ("ppo", "ent_coef", XuanCe("ent_coef")),
    ("ppo", "vf_coef", XuanCe("vf_coef")),
    ("ppo", "max_grad_norm", XuanCe("grad_clip_norm")),
    ("ppo", "normalize_advantage", XuanCe("use_advnorm")),
    ("ppo", "adv_norm_scope", ADV_NORM_SCOPE),
    ("ppo", "normalize_obs", NORM_OBS),
    ("ppo", "normalize_reward", NORM_REWARD),
    ("ppo", "norm_clip", XuanCe("obsnorm_range")),
    ("ppo", "cnn_filters", CNN_ATARI),
    ("ppo", "cnn_kernels", CNN_ATARI),
    ("ppo", "cnn_strides", CNN_ATARI),
    ("ppo", "cnn_paddings", XuanCeDerived("pixels only: AC_CNN_Atari's padding (kernel - stride) // 2 (xuance/torch/utils/layers.py cnn_block)")),
    ("ppo", "cnn_pool", XuanCeDerived("pixels only: AC_CNN_Atari flattens the last conv layer, no pool")),
    ("ppo", "cnn_input_scale", XuanCeDerived("pixels only: AC_CNN_Atari divides the observation by 255")),
    ("ppo", "cnn_init_gain", XuanCeDerived("pixels only: AC_CNN_Atari's _init_layer: orthogonal gain sqrt(2) on the conv layers and the fc layers (rep_arch)")),
    ("ppo", "init_log_std", INIT_LOG_STD),
    ("ppo", "mean_activation", MEAN_ACTIVATION),
    ("ppo", "clip_actions", CLIP_ACTIONS),
    ("ppo", "n_concepts", Authors("K = 10")),
    ("ppo", "concept_warmup", CONCEPTS_OWN),
    ("ppo", "concept_standardise", CONCEPTS_STANDARDISED),
    ("ppo", "concept_precision", CONCEPTS_PRECISION),
    ("ppo", "concept_features", CONCEPTS_RAW),
    ("ppo", "pseudo_count", BELIEF_PLAIN),
    ("ppo", "forgetting", BELIEF_PLAIN),
    ("ppo", "beta_start", Authors("beta = min(t / 49000, 0.05), t in minibatch updates")),
    ("ppo", "beta_end", Authors("beta = min(t / 49000, 0.05), t in minibatch updates")),
    ("ppo", "beta_steps", Authors("beta reaches 0.05 after 0.05 * 49000 minibatch updates")),
    // A2C.
    ("a2c", "rep_arch", Deviation("XuanCe's CartPole A2C uses [128] (its MuJoCo A2C [256]); kept at 256 because the committed Pendulum A2C rows use it, and A2C is in no HI comparison")),
    ("a2c", "net_arch", Deviation("as rep_arch: XuanCe's CartPole A2C [128], MuJoCo A2C [256]")),
    ("a2c", "critic_arch", Deviation("as rep_arch: XuanCe's CartPole A2C [128], MuJoCo A2C [256]")),
    ("a2c", "n_steps", Deviation("XuanCe's CartPole A2C horizon_size is 256; the Pendulum rows set 16 (rl-zoo's)")),
    ("a2c", "n_epochs", XuanCe("n_epochs")),
    ("a2c", "n_minibatches", Deviation("XuanCe's CartPole A2C has n_minibatch 8 (eight steps on shuffled eighths of each rollout); the default takes one step on the whole rollout, as the committed discrete and Pendulum A2C rows ran; table1-continuous's BipedalWalker-v3 row sets XuanCe's 5 epochs of 8, its MuJoCo rows XuanCe's 1 of 1")),
    ("a2c", "activation", XuanCe("activation")),
    ("a2c", "n_envs", XuanCe("parallels")),
    ("a2c", "learning_rate", XuanCe("learning_rate")),
    ("a2c", "adam_eps", ADAM_EPS),
    ("a2c", "gamma", XuanCe("gamma")),
    ("a2c", "gae_lambda", XuanCe("gae_lambda")),
    ("a2c", "ent_coef", XuanCe("ent_coef")),
    ("a2c", "vf_coef", XuanCe("vf_coef")),
    ("a2c", "max_grad_norm", XuanCe("grad_clip_norm")),
    ("a2c", "normalize_advantage", XuanCe("use_advnorm")),
    ("a2c", "adv_norm_scope", ADV_NORM_SCOPE),
    ("a2c", "normalize_obs", NORM_OBS),
    ("a2c", "normalize_reward", NORM_REWARD),
    ("a2c", "norm_clip", XuanCe("obsnorm_range")),
    ("a2c", "init_log_std", INIT_LOG_STD),
    ("a2c", "mean_activation", MEAN_ACTIVATION),
    ("a2c", "clip_actions", CLIP_ACTIONS),
    // Off-policy continuous families.
    ("sac", "net_arch", XuanCe("actor_hidden_size")),
    ("sac", "critic_arch", XuanCe("critic_hidden_size")),
    ("sac", "activation", Deviation("XuanCe's MuJoCo SAC uses leaky_relu (its Pendulum SAC relu); the MuJoCo rows set leaky_relu in their specs, the committed Pendulum rows use relu")),
    ("sac", "n_envs", XuanCe("parallels")),
    ("sac", "learning_rate", XuanCe("learning_rate_actor")),
    ("sac", "critic_learning_rate", XuanCe("learning_rate_critic")),
    ("sac", "adam_eps", ADAM_EPS_OFF),
    ("sac", "gamma", XuanCe("gamma")),
    ("sac", "tau", XuanCe("tau")),
    ("sac", "buffer_size", XuanCe("buffer_size")),
    ("sac", "batch_size", XuanCe("batch_size")),
    ("sac", "learning_starts", WARMUP_UNIFORM),
    ("sac", "train_freq", XuanCe("training_frequency")),
    ("sac", "gradient_steps", ONE_STEP),
    ("sac", "auto_alpha", XuanCe("use_automatic_entropy_tuning")),
    ("sac", "alpha", XuanCeDerived("with automatic tuning XuanCe starts log_alpha at 0 (alpha = 1); its `alpha: 0.2` is unused")),
    ("sac", "target_entropy", XuanCeDerived("0 means -action_dim, XuanCe's target")),
    ("sac", "n_concepts", Suite("K = 10 as for the discrete HI agents")),
    ("sac", "concept_warmup", CONCEPTS_OWN),
    ("sac", "beta_start", Suite("fusion weight of the Gaussian belief (paper eq. 12 gives no schedule)")),
    ("sac", "beta_end", Suite("fusion weight of the Gaussian belief (paper eq. 12 gives no schedule)")),
    ("sac", "beta_steps", Suite("fusion weight ramp over the 1M-step budget")),
    ("sac", "variance_fix", Suite("eq. 11 as written (the documented fix is an option)")),
    ("sac", "variance_fix_value", Suite("decay or floor of the documented fix")),
    ("sac", "act_fused", Suite("acting with the fused distribution is an option")),
    ("td3", "net_arch", XuanCe("actor_hidden_size")),
    ("td3", "critic_arch", XuanCe("critic_hidden_size")),
    ("td3", "activation", Deviation("XuanCe's MuJoCo TD3 uses leaky_relu; the MuJoCo rows set it in their specs, the committed Pendulum rows use relu")),
    ("td3", "n_envs", XuanCe("parallels")),
    ("td3", "learning_rate", XuanCe("learning_rate_actor")),
    ("td3", "critic_learning_rate", XuanCe("learning_rate_critic")),
    ("td3", "adam_eps", ADAM_EPS_OFF),
    ("td3", "gamma", XuanCe("gamma")),
    ("td3", "tau", XuanCe("tau")),
    ("td3", "buffer_size", XuanCe("buffer_size")),
    ("td3", "batch_size", XuanCe("batch_size")),
    ("td3", "learning_starts", WARMUP_UNIFORM),
    ("td3", "train_freq", XuanCe("training_frequency")),
    ("td3", "gradient_steps", ONE_STEP),
    ("td3", "policy_delay", XuanCe("actor_update_delay")),
    ("td3", "exploration_noise_start", XuanCe("start_noise")),
    ("td3", "exploration_noise_end", XuanCe("end_noise")),
    ("td3", "exploration_noise_steps", XuanCeDerived("XuanCe's linear decay reaches end_noise after running_steps / parallels env steps; 0 (the whole run) is the same on its MuJoCo file, where start_noise = end_noise; the BipedalWalker-v3 row sets 2M / 10 = 200,000")),
    ("td3", "target_policy_noise", XuanCeDerived("0.2, fixed in XuanCe's TD3 learner")),
    ("td3", "target_noise_clip", XuanCeDerived("0.5, fixed in XuanCe's TD3 learner")),
    ("td3", "actor_q", Suite("the paper's TD3 actor loss on min(Q1, Q2); q1 is TD3's original")),
    ("td3", "n_concepts", Authors("K = 40 (the authors' HI-TD3 config)")),
    ("td3", "concept_warmup", CONCEPTS_OWN),
    ("td3", "eta", Suite("EMA rate of the directional belief (docs/method.md)")),
    ("td3", "perturbation", Suite("size c of the belief-blended step (docs/method.md)")),
    ("ddpg", "net_arch", XuanCe("actor_hidden_size")),
    ("ddpg", "critic_arch", XuanCe("critic_hidden_size")),
    ("ddpg", "activation", Deviation("XuanCe's MuJoCo DDPG uses leaky_relu (its Pendulum DDPG relu); the committed Pendulum rows use relu")),
    ("ddpg", "n_envs", XuanCe("parallels")),
    ("ddpg", "learning_rate", XuanCe("learning_rate_actor")),
    ("ddpg", "critic_learning_rate", XuanCe("learning_rate_critic")),
    ("ddpg", "adam_eps", ADAM_EPS_OFF),
    ("ddpg", "gamma", XuanCe("gamma")),
    ("ddpg", "tau", XuanCe("tau")),
    ("ddpg", "buffer_size", XuanCe("buffer_size")),
    ("ddpg", "batch_size", XuanCe("batch_size")),
    ("ddpg", "learning_starts", WARMUP_UNIFORM),
    ("ddpg", "exploration_noise_start", XuanCe("start_noise")),
    ("ddpg", "exploration_noise_end", XuanCe("end_noise")),
    ("ddpg", "exploration_noise_steps", XuanCeDerived("XuanCe's linear decay reaches end_noise after running_steps / parallels env steps; 0 (the whole run) is the default, table1-continuous's MuJoCo rows set 1M / 4 = 250,000 and its BipedalWalker-v3 row 2M / 10 = 200,000")),
];

/// Where the default of `key` for `algo` comes from (`None`: not recorded).
#[must_use]
pub fn origin(algo: &str, key: &str) -> Option<Origin> {
    let fam = super::algorithm(algo).ok()?.family();
    ROWS.iter()
        .find(|(f, k, _)| *f == fam && *k == key)
        .map(|&(_, _, o)| o)
}

/// One line for `hirl list --algo NAME`: `XuanCe 1.4.4 <file>: <key>`, etc.
#[must_use]
pub fn describe(algo: &str, key: &str) -> String {
    let file = config_file(algo).unwrap_or("(no XuanCe config)");
    match origin(algo, key) {
        Some(XuanCe(k)) => format!("XuanCe 1.4.4 {file}: {k}"),
        Some(XuanCeDerived(how)) => format!("XuanCe 1.4.4 {file}: {how}"),
        Some(Authors(what)) => format!("authors' code: {what}"),
        Some(Suite(why)) => format!("this suite: {why}"),
        Some(Deviation(why)) => format!("DEVIATION from XuanCe 1.4.4 {file}: {why}"),
        None => "this suite (not recorded)".to_string(),
    }
}
