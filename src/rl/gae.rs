//! Generalised advantage estimation, GAE(lambda), as Stable-Baselines3 computes it.

/// Advantages and returns of one rollout. `dones[t]` marks an episode ending after step `t`
/// (a truncated step's reward already includes `gamma * V(final observation)`); `last_value` is
/// V of the observation after the rollout's last step.
pub fn gae(
    rewards: &[f32],
    values: &[f32],
    dones: &[bool],
    last_value: f32,
    gamma: f32,
    lambda: f32,
) -> (Vec<f32>, Vec<f32>) {
    let n = rewards.len();
    let mut adv = vec![0.0; n];
    let mut running = 0.0;
    for t in (0..n).rev() {
        let next_value = if t + 1 == n {
            last_value
        } else {
            values[t + 1]
        };
        let not_done = if dones[t] { 0.0 } else { 1.0 };
        let delta = rewards[t] + gamma * next_value * not_done - values[t];
        running = delta + gamma * lambda * not_done * running;
        adv[t] = running;
    }
    let returns = adv.iter().zip(values).map(|(a, v)| a + v).collect();
    (adv, returns)
}

#[cfg(test)]
mod tests {
    use super::gae;

    fn close(a: &[f32], b: &[f32]) {
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() < 1e-5, "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn hand_computed_with_an_episode_end_and_bootstrap() {
        // gamma 0.5, lambda 0.5; the episode ends after step 1; V(after step 2) = 4.
        let r = [1.0, 2.0, 3.0];
        let v = [0.5, 1.0, 2.0];
        let (adv, ret) = gae(&r, &v, &[false, true, false], 4.0, 0.5, 0.5);
        // t=2: delta = 3 + 0.5*4 - 2 = 3;                  A2 = 3
        // t=1: delta = 2 + 0 - 1 = 1 (done: no bootstrap);  A1 = 1
        // t=0: delta = 1 + 0.5*1 - 0.5 = 1;                A0 = 1 + 0.25*1 = 1.25
        close(&adv, &[1.25, 1.0, 3.0]);
        close(&ret, &[1.75, 2.0, 5.0]);
    }

    #[test]
    fn truncation_bootstraps_through_the_reward() {
        // A truncated step's reward carries gamma * V(final obs) = 0.9 * 10: it is then a done step.
        let (adv, _) = gae(&[1.0 + 0.9 * 10.0], &[2.0], &[true], 123.0, 0.9, 0.95);
        close(&adv, &[8.0]);
    }

    #[test]
    fn lambda_one_gives_discounted_returns() {
        let (_, ret) = gae(
            &[1.0, 1.0, 1.0],
            &[0.0, 0.0, 0.0],
            &[false, false, false],
            0.0,
            0.9,
            1.0,
        );
        close(&ret, &[1.0 + 0.9 + 0.81, 1.0 + 0.9, 1.0]);
    }
}
