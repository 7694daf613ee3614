//! The RL problem of Definition 6 with the whole tree in the loop: the world runs under the compiled
//! tree, and only while the tree's running leaf is the learned action does the policy act.
//!
//! Reward after each of the action's steps: `m_p` when its postcondition holds, else `m_acc` when any
//! of its ACCs is false, else `m_t`; plus the world's own reward terms, each weighted by its setting
//! (minecraft's `m_damage` per point of damage dealt to hostiles and `m_death` on death, extensions from
//! the paper's public code; all default to 0). When the episode goes on while the rest of the tree runs
//! (an ACC was violated without `end_on_acc`), every world tick until the action runs again adds
//! Definition 6's reward for that tick (`m_acc` while an ACC is false, else `m_t`, and the world's
//! terms of that tick) to the step that handed over: the repair is the consequence of
//! that step, and the paper gives `M_ACC` "for every timestep in which the ACC is violated". The
//! policy sees the repair as one (long) transition, a semi-MDP step. The action's episode ends
//! when the postcondition holds, the world reports a terminal outcome (death), or `max_steps` of its steps pass (a truncation), and,
//! with `end_on_acc`, when an ACC is violated: then the world is *not* reset; the rest of the tree
//! repairs the ACC and the next episode starts when the action runs again.

use crate::ir::{ActionId, RlConfig};
use crate::rng::episode_seed;
use crate::runtime::{Choice, Controller, Mission, Run};
use crate::tick::Status;
use crate::world::{Scenario, World};
use std::sync::Arc;

/// What one step of the learned action led to.
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    pub reward: f32,
    /// The part of `reward` that shaping added (0 without `shaping`), so that the unshaped
    /// return can be told apart.
    pub shaping: f32,
    /// The episode ended for good (no bootstrapping).
    pub terminated: bool,
    /// The episode was cut by a step limit: bootstrap from `final_obs`.
    pub truncated: bool,
    /// When the episode ended (terminated or truncated): the observation it ended at. An episode
    /// that ended while the rest of the tree ran ends at the observation of the world's last tick.
    pub final_obs: Option<Vec<f32>>,
    /// The observation at which the policy acts next (the next episode's first, after an end).
    pub obs: Vec<f32>,
    /// An ACC of the action was false after the step.
    pub acc_violated: bool,
    /// The postcondition held after the step.
    pub post: bool,
}

/// What PPO trains against: a discrete-action environment that keeps running across episodes.
pub trait Env {
    fn obs_len(&self) -> usize;
    fn n_actions(&self) -> usize;
    /// The observation the policy acts on now.
    fn observe(&self) -> Vec<f32>;
    fn step(&mut self, action: usize) -> Result<Step, String>;
    /// Where the environment is, for a checkpoint to bring it back to exactly; `None` if it cannot.
    fn resume_point(&self) -> Option<ResumePoint> {
        None
    }
    /// Whether the rewards are shaped (then the log shows the unshaped return as well).
    fn shaped(&self) -> bool {
        false
    }
}

/// Where a training environment is: which world of its stream it is in, and the learned action's
/// steps since that world began. Worlds are deterministic given their seed and the controls they
/// get, so starting that world afresh and replaying the steps brings the environment back exactly
/// (the world's own generator included), without saving any world's state.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ResumePoint {
    /// Worlds started so far; the current one is the last.
    pub worlds: usize,
    /// The policy's actions in the current world, in order.
    pub actions: Vec<u8>,
}

/// The other actions of the tree on their scripted skills; the learned one hands the tick back.
struct AllBut(ActionId);

impl<W: World> Controller<W> for AllBut {
    #[inline]
    fn control(&mut self, m: &Mission<W>, action: ActionId, world: &mut W) -> Choice<W::Control> {
        if action == self.0 {
            Choice::Hand
        } else {
            world.act(m.skills[action.0 as usize]).into()
        }
    }
}

/// A training environment for one learned action in one scenario.
pub struct TrainEnv<'m, W: World> {
    run: Run<'m, W>,
    /// The missions of the action's training scenarios, in the order listed; each world is one of
    /// them, drawn from the world's seed (the only one, with one).
    missions: Vec<&'m Mission<W>>,
    pub action: ActionId,
    pub cfg: RlConfig,
    seed: u64,
    /// Worlds started so far (for seeding each start).
    worlds: usize,
    /// The action's steps in the current episode.
    pub episode_steps: u32,
    /// Set when the world was reset since the action last acted.
    reset_since_step: bool,
    /// The world's reward terms of the last step.
    terms: Vec<f64>,
    /// The policy's actions since the current world began (see [`ResumePoint`]).
    since_reset: Vec<u8>,
    /// The observation of the last world that ended while other actions ran, until the step
    /// that handed over reports it.
    ended_at: Option<Vec<f32>>,
}

/// What the world ticks on the way back to the learned action earn it.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Charge {
    /// Nothing: a new episode begins there (after a reset, or one that ended).
    Nothing,
    /// The ticks of the repair its last step handed over (Definition 6's reward for each), until
    /// the first new world: one long transition.
    Handover,
}

/// Worlds started in a row without the learned action ever running: the scenario cannot train it.
const MAX_IDLE_WORLDS: usize = 50;

impl<'m, W: World> TrainEnv<'m, W> {
    pub fn new(
        m: &'m Mission<W>,
        action: ActionId,
        cfg: RlConfig,
        seed: u64,
    ) -> Result<TrainEnv<'m, W>, String> {
        TrainEnv::across(vec![m], action, cfg, seed)
    }

    /// An environment whose worlds are drawn from several missions (an action trained in a list
    /// of scenarios): world `k` of the stream is a world of mission `pick(seed, k)`.
    pub fn across(
        missions: Vec<&'m Mission<W>>,
        action: ActionId,
        cfg: RlConfig,
        seed: u64,
    ) -> Result<TrainEnv<'m, W>, String> {
        TrainEnv::in_world(missions, action, cfg, seed, 1)
    }

    /// Which mission world `k` of a stream from `seed` is drawn from.
    fn pick(missions: &[&'m Mission<W>], seed: u64, k: usize) -> &'m Mission<W> {
        if missions.len() == 1 {
            return missions[0];
        }
        let mut rng = crate::rng::Rng::new(episode_seed(seed, k) ^ 0x5CE7_A210_D4A3_17C1);
        missions[rng.below(missions.len() as u32) as usize]
    }

    /// An environment in world `worlds - 1` of its stream, the tree run up to the learned action.
    fn in_world(
        missions: Vec<&'m Mission<W>>,
        action: ActionId,
        cfg: RlConfig,
        seed: u64,
        worlds: usize,
    ) -> Result<TrainEnv<'m, W>, String> {
        if missions.is_empty() {
            return Err("a training environment needs a scenario to train in".into());
        }
        let m = Self::pick(&missions, seed, worlds - 1);
        let mut env = TrainEnv {
            run: Run::new(m, m.world(episode_seed(seed, worlds - 1))),
            missions,
            action,
            cfg,
            seed,
            worlds,
            episode_steps: 0,
            reset_since_step: false,
            terms: vec![0.0; m.world.rewards.len()],
            since_reset: Vec::new(),
            ended_at: None,
        };
        env.advance(Charge::Nothing)?;
        Ok(env)
    }

    /// The environment `TrainEnv::new(m, action, cfg, seed)` was in at `point`: its world started
    /// afresh and the policy's steps in it replayed.
    pub fn resume(
        missions: Vec<&'m Mission<W>>,
        action: ActionId,
        cfg: RlConfig,
        seed: u64,
        point: &ResumePoint,
    ) -> Result<TrainEnv<'m, W>, String> {
        let Some(m) = missions.first() else {
            return Err("a training environment needs a scenario to train in".into());
        };
        let n = m.world.primitive_actions.len();
        if point.worlds == 0 || point.actions.iter().any(|&a| a as usize >= n) {
            return Err(format!(
                "a resume point in world {} with actions outside 0..{n}",
                point.worlds
            ));
        }
        let mut env = TrainEnv::in_world(missions, action, cfg, seed, point.worlds)?;
        for &a in &point.actions {
            env.step_action(a as usize)?;
        }
        if env.worlds != point.worlds {
            return Err("replaying the resume point's steps ended another world: the checkpoint does not fit this environment".into());
        }
        Ok(env)
    }

    /// The world as it is now, as the policy will act on it.
    pub fn world(&self) -> &W {
        &self.run.world
    }

    /// World steps since the episode began.
    pub fn ticks(&self) -> u32 {
        self.run.ticks()
    }

    /// The scenario of the world it is in (one of its missions').
    pub fn scenario_name(&self) -> &str {
        self.run.mission.scenario.name()
    }

    /// The world, to stage a situation (tests).
    pub fn world_mut(&mut self) -> &mut W {
        &mut self.run.world
    }

    /// The observation the policy acts on now.
    pub fn observation(&self) -> Vec<f32> {
        let mut o = vec![0.0; self.run.mission.world.observation_size];
        let skill = self.run.mission.skills[self.action.0 as usize];
        self.run.world.observe(skill, &mut o);
        o
    }

    fn new_world(&mut self) {
        let m = Self::pick(&self.missions, self.seed, self.worlds);
        let world = m.world(episode_seed(self.seed, self.worlds));
        // Every mission is the same tree in another scenario: the run goes on as after a restart.
        self.run.mission = m;
        self.run.restart(world);
        self.worlds += 1;
        self.reset_since_step = true;
        self.since_reset.clear();
    }

    /// Adds the world's reward terms of the last step, weighted by the configuration's settings,
    /// one by one (so the sum rounds the same whatever the number of terms).
    fn add_world_reward(&mut self, reward: &mut f64) {
        self.run.world.reward_terms(&mut self.terms);
        for (w, amount) in self.cfg.world_rewards.iter().zip(&self.terms) {
            *reward += w * amount;
        }
    }

    /// The shaping potential of the world now (0 without `shaping`): potential-based shaping
    /// adds `gamma * phi(s') - phi(s)` to each of the learner's transitions, which leaves the RL
    /// problem's optimal policies as they were (Ng, Harada and Russell 1999).
    fn potential(&self) -> f64 {
        self.cfg
            .shaping
            .as_ref()
            .map_or(0.0, |s| s.expr.eval(self.run.world.sensors()))
    }

    fn episode_over(&self) -> bool {
        self.run.world.outcome().is_some()
            || self.run.ticks() >= self.run.mission.scenario.max_steps()
    }

    /// Runs the tree (other actions on their scripted skills) until the learned action is the
    /// running leaf. A new world starts when the mission completes, the world reports an outcome,
    /// or the scenario's step limit passes. With [`Charge::Handover`], returns the reward the world
    /// ticks on the way earn the learned action (until the first new world); else 0.
    fn advance(&mut self, charge: Charge) -> Result<f64, String> {
        let mut charge = charge == Charge::Handover;
        let start_worlds = self.worlds;
        let mut reward = 0.0;
        loop {
            if self.worlds - start_worlds > MAX_IDLE_WORLDS {
                let m = self.run.mission;
                return Err(format!(
                    "`{}` never ran in {MAX_IDLE_WORLDS} episodes of scenario `{}`: it cannot be trained there",
                    m.action_name(self.action),
                    m.scenario.name()
                ));
            }
            let d = self.run.decide(&mut AllBut(self.action));
            match d.chosen {
                Some((_, None)) => return Ok(reward),
                _ if d.root == Status::Success => {
                    if charge {
                        self.ended_at = Some(self.observation());
                    }
                    charge = false;
                    self.new_world();
                    continue;
                }
                Some((a, Some(c))) => self.run.step(Some((a, c))),
                None => self.run.step(None),
            };
            if charge {
                reward += if self.run.acc_violated(self.action) {
                    self.cfg.m_acc
                } else {
                    self.cfg.m_t
                };
                self.add_world_reward(&mut reward);
            }
            if self.episode_over() {
                if charge {
                    self.ended_at = Some(self.observation());
                }
                charge = false;
                self.new_world();
            }
        }
    }

    /// Leaves the current world for the next of the stream, the tree run up to the learned action
    /// (an episode given up, as a Gymnasium `reset()` mid-episode does).
    pub fn next_world(&mut self) -> Result<(), String> {
        self.new_world();
        self.episode_steps = 0;
        self.advance(Charge::Nothing).map(|_| ())
    }

    /// Applies the policy's primitive action (an index into the Discrete action space).
    fn step_action(&mut self, action: usize) -> Result<Step, String> {
        let phi_before = self.potential();
        self.reset_since_step = false;
        // Primitive action spaces are small (the vocabulary has a handful); u8 holds them.
        self.since_reset.push(action as u8);
        self.run.step(Some((self.action, W::primitive(action))));
        self.episode_steps += 1;
        let post = self.run.post_holds(self.action);
        let acc_violated = self.run.acc_violated(self.action);
        let ended = self.run.world.outcome().is_some();
        let cfg = &self.cfg;
        let mut reward = if post {
            cfg.m_p
        } else if acc_violated {
            cfg.m_acc
        } else {
            cfg.m_t
        };
        self.add_world_reward(&mut reward);
        let cfg = &self.cfg;
        let terminated = post || ended || (cfg.end_on_acc && acc_violated);
        let out_of_time = self.run.ticks() >= self.run.mission.scenario.max_steps();
        let truncated = !terminated && (self.episode_steps >= cfg.max_steps || out_of_time);
        let final_obs = (terminated || truncated).then(|| self.observation());
        // Where the learner's transition ends: a terminal state has potential 0; a truncated
        // episode ends here; otherwise at the next decision, after the handover below.
        let phi_end = if terminated { 0.0 } else { self.potential() };
        if terminated || truncated {
            self.episode_steps = 0;
            if ended || post || out_of_time {
                // After success the rest of the tree would finish the mission; a fresh start trains more.
                self.new_world();
            }
        }
        let handed_over = self.advance(if terminated || truncated {
            Charge::Nothing
        } else {
            Charge::Handover
        })?;
        reward += handed_over;
        // The world ended under other actions before the learned one ran again: the episode is over.
        let ended_between = !(terminated || truncated) && self.reset_since_step;
        let ended_at = self.ended_at.take();
        if ended_between {
            self.episode_steps = 0;
        }
        let mut shaping = 0.0;
        if self.cfg.shaping.is_some() {
            let phi_next = if terminated || truncated {
                phi_end
            } else if ended_between {
                0.0
            } else {
                self.potential()
            };
            shaping = self.cfg.ppo.gamma * phi_next - phi_before;
            reward += shaping;
        }
        Ok(Step {
            reward: reward as f32,
            shaping: shaping as f32,
            terminated: terminated || ended_between,
            truncated,
            final_obs: if ended_between { ended_at } else { final_obs },
            obs: self.observation(),
            acc_violated,
            post,
        })
    }
}

impl<W: World> Env for TrainEnv<'_, W> {
    fn obs_len(&self) -> usize {
        self.run.mission.world.observation_size
    }
    fn n_actions(&self) -> usize {
        self.run.mission.world.primitive_actions.len()
    }
    fn observe(&self) -> Vec<f32> {
        self.observation()
    }
    fn step(&mut self, action: usize) -> Result<Step, String> {
        self.step_action(action)
    }
    fn resume_point(&self) -> Option<ResumePoint> {
        Some(ResumePoint {
            worlds: self.worlds,
            actions: self.since_reset.clone(),
        })
    }
    fn shaped(&self) -> bool {
        self.cfg.shaping.is_some()
    }
}

/// A training environment one episode at a time, as Gymnasium's `Env` is: `reset` starts an
/// episode, `step` acts in it. A world's [`crate::registry::Driver`] builds one without its caller
/// naming the world type (the Python package's environments are these).
pub trait EpisodeEnv: Send {
    fn obs_len(&self) -> usize;
    fn n_actions(&self) -> usize;
    /// Starts an episode and returns its first observation. With `seed`: the first world of that
    /// seed's stream. Without: where the last episode's end led (the world goes on after an ACC
    /// ended it under `end_on_acc`), or, if an episode is under way, the next world of the stream.
    fn reset(&mut self, seed: Option<u64>) -> Result<Vec<f32>, String>;
    /// One step of the learned action; after an end, the environment has already moved on to
    /// where the next episode starts (as `btc train`'s environment does).
    fn step(&mut self, action: usize) -> Result<Step, String>;
    /// The world as text, with its status line (`btc run --render`'s frame).
    fn render(&self) -> String;
    /// The world's shapes as the HTML replay draws them: its backdrop, then what moves.
    fn shapes(&self) -> Vec<crate::world::Shape>;
}

/// A [`TrainEnv`] that owns its missions, so that it can outlive the caller's borrow (a Python
/// object holds it).
pub struct OwnedEnv<W: World> {
    // Declared before `missions`, so dropped before them: it borrows the missions.
    env: TrainEnv<'static, W>,
    missions: Arc<[Mission<W>]>,
    /// No step has been taken since the episode began.
    at_start: bool,
}

impl<W: World> OwnedEnv<W>
where
    Mission<W>: Sync,
{
    pub fn new(
        mission: Mission<W>,
        action: ActionId,
        cfg: RlConfig,
        seed: u64,
    ) -> Result<OwnedEnv<W>, String> {
        OwnedEnv::across(vec![mission], action, cfg, seed)
    }

    /// Worlds drawn from several missions, as [`TrainEnv::across`]; `missions` is not empty.
    pub fn across(
        missions: Vec<Mission<W>>,
        action: ActionId,
        cfg: RlConfig,
        seed: u64,
    ) -> Result<OwnedEnv<W>, String> {
        let missions: Arc<[Mission<W>]> = missions.into();
        let env = TrainEnv::across(Self::borrow(&missions), action, cfg, seed)?;
        Ok(OwnedEnv {
            env,
            missions,
            at_start: true,
        })
    }

    /// The missions for as long as `missions` lives. Sound because the `Arc`'s contents never
    /// move or change, and every `TrainEnv` holding the references is a field declared (so
    /// dropped) before the `Arc` it came from, and never handed out.
    fn borrow(missions: &Arc<[Mission<W>]>) -> Vec<&'static Mission<W>> {
        // SAFETY: see above; the references never outlive the `OwnedEnv` that owns `missions`.
        let all: &'static [Mission<W>] = unsafe { &*Arc::as_ptr(missions) };
        all.iter().collect()
    }
}

impl<W: World> EpisodeEnv for OwnedEnv<W>
where
    Mission<W>: Sync,
{
    fn obs_len(&self) -> usize {
        self.missions[0].world.observation_size
    }
    fn n_actions(&self) -> usize {
        self.missions[0].world.primitive_actions.len()
    }
    fn reset(&mut self, seed: Option<u64>) -> Result<Vec<f32>, String> {
        match seed {
            Some(s) => {
                let (action, cfg) = (self.env.action, self.env.cfg.clone());
                self.env = TrainEnv::across(Self::borrow(&self.missions), action, cfg, s)?;
            }
            None if !self.at_start => self.env.next_world()?,
            None => {}
        }
        self.at_start = true;
        Ok(self.env.observation())
    }
    fn step(&mut self, action: usize) -> Result<Step, String> {
        if action >= self.n_actions() {
            return Err(format!(
                "action {action} is outside the action space 0..{}",
                self.n_actions()
            ));
        }
        let s = self.env.step_action(action)?;
        self.at_start = s.terminated || s.truncated;
        Ok(s)
    }
    fn render(&self) -> String {
        let w = self.env.world();
        format!("{}t={} {}\n", w.render(), self.env.ticks(), w.status())
    }
    fn shapes(&self) -> Vec<crate::world::Shape> {
        let w = self.env.world();
        let mut out = Vec::new();
        w.backdrop(&mut out);
        w.shapes(&mut out);
        out
    }
}

/// The training environment of `action` in configuration `config` of a compiled tree, in
/// `scenario` (a number or a file, as `btc run --scenario` takes; default the learn block's
/// `scenario = N`), its worlds drawn from `seed`.
pub fn episode_env<W: World>(
    c: &crate::compiled::Compiled,
    action: &str,
    config: &str,
    scenario: Option<&crate::options::ScenarioRef>,
    seed: u64,
) -> Result<OwnedEnv<W>, String>
where
    Mission<W>: Sync,
{
    let (tree, p, bt) = (c.path.as_path(), &c.program, &c.bt);
    let learned: Vec<&str> = p
        .learned
        .iter()
        .map(|l| p.action(l.action).name.as_str())
        .collect();
    let a = p
        .action_by_name(action)
        .filter(|a| p.learned(*a).is_some())
        .ok_or_else(|| {
            format!(
                "`{action}` is not a learned action of this tree; its learned actions are: {}",
                learned.join(", ")
            )
        })?;
    let configs = &p.learned(a).expect("checked above").configs;
    let cfg = configs.iter().find(|c| c.name == config).ok_or_else(|| {
        let names: Vec<&str> = configs.iter().map(|c| c.name.as_str()).collect();
        format!(
            "`{action}` has no configuration `{config}`; it has: {}",
            names.join(", ")
        )
    })?;
    let scenarios: Vec<W::Scenario> = match (scenario, cfg.scenarios.as_slice()) {
        (Some(s), _) => vec![crate::world::load_scenario::<W>(
            p.world,
            &crate::project::scenario_path(tree, p.world, s)?,
        )?],
        (None, []) => {
            return Err(format!(
                "the learn block gives `{action}` no `scenario = N` (or `\"FILE\"`) to train in: name a scenario"
            ))
        }
        (None, ns) => ns
            .iter()
            .map(|n| crate::project::training_scenario::<W>(tree, p.world, n))
            .collect::<Result<_, _>>()?,
    };
    let missions = scenarios
        .into_iter()
        .map(|s| Mission::new(p, bt, s))
        .collect::<Result<_, _>>()?;
    OwnedEnv::across(missions, a, cfg.clone(), seed)
}
