//! Reinforcement learning of `learn` actions: the environment of Definition 6 with the tree in the
//! loop and GAE, and, with the `torch` feature, PPO on libtorch, the training lanes and the driver
//! behind `btc train` (restarts, progress, plots, summary).

pub mod env;
pub mod gae;
#[cfg(feature = "torch")]
pub mod lock;
#[cfg(feature = "torch")]
pub mod plot;
#[cfg(feature = "torch")]
pub mod ppo;
#[cfg(feature = "torch")]
pub mod sweep;
#[cfg(feature = "torch")]
pub mod train;
