//! The evaluation table's 95% intervals, against values worked out by hand or published.

use btc::eval::tally::{t975, wilson95};
use btc::eval::{summarise, Episode};

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn wilson_intervals_match_the_published_values_and_stay_in_range() {
    // Wilson (1927), as tabulated by Newcombe (1998), Table I: 81/263 -> 0.2553-0.3662, 15/148 ->
    // 0.0624-0.1605, 0/20 -> 0-0.1611, 1/29 -> 0.0061-0.1718.
    for (k, n, lo, hi) in [
        (81, 263, 25.53, 36.62),
        (15, 148, 6.24, 16.05),
        (0, 20, 0.0, 16.11),
        (1, 29, 0.61, 17.18),
    ] {
        let [l, h] = wilson95(k, n);
        assert!(close(l, lo, 0.01) && close(h, hi, 0.01), "{k}/{n}: {l}-{h}");
    }
    // All successes mirror none; no trials say nothing.
    let [l, h] = wilson95(20, 20);
    assert!(close(l, 100.0 - 16.11, 0.01) && h == 100.0, "{l}-{h}");
    assert_eq!(wilson95(0, 0), [0.0, 100.0]);
}

#[test]
fn student_t_quantiles_match_the_tables() {
    for (df, t) in [
        (1, 12.7062),
        (2, 4.3027),
        (10, 2.2281),
        (30, 2.0423),
        (31, 2.0395),
        (60, 2.0003),
        (120, 1.9799),
        (1000, 1.9623),
    ] {
        assert!(close(t975(df), t, 1e-4), "df {df}: {}", t975(df));
    }
}

#[test]
fn a_row_carries_the_intervals_of_its_figures() {
    let ep = |steps, success, violation_steps| Episode {
        steps,
        success,
        died: !success,
        violated: violation_steps > 0,
        violation_steps,
        figures: Vec::new(),
    };
    // Violation steps 0, 6, 12 (mean 6, sample SD 6): 6 +- 4.3027 * 6 / sqrt 3, cut at 0.
    let row = summarise(
        "c",
        &[ep(10, true, 0), ep(20, true, 6), ep(30, false, 12)],
        &[],
    );
    let [lo, hi] = row.violation_steps_mean_ci95.unwrap();
    assert_eq!(lo, 0.0);
    assert!(close(hi, 6.0 + 4.3027 * 6.0 / 3f64.sqrt(), 1e-3), "{hi}");
    // Completion over the two successes: 15 +- 12.7062 * 7.0711 / sqrt 2.
    let [lo, hi] = row.completion_steps_mean_ci95.unwrap();
    let half = 12.7062 * 50f64.sqrt() / 2f64.sqrt();
    assert!(
        close(lo, 0.0f64.max(15.0 - half), 1e-3) && close(hi, 15.0 + half, 1e-2),
        "{lo}-{hi}"
    );
    // 2 of 3 violated, 2 of 3 succeeded, 1 of 3 died: Wilson's intervals of those counts.
    let pct = |k| wilson95(k, 3).map(|x| (x * 1000.0).round() / 1000.0);
    assert_eq!(row.violation_episodes_pct_ci95, pct(2));
    assert_eq!(row.success_pct_ci95, pct(2));
    assert_eq!(row.death_pct_ci95, pct(1));
    // One success is no interval.
    let row = summarise("c", &[ep(10, true, 0), ep(20, false, 0)], &[]);
    assert_eq!(row.completion_steps_mean_ci95, None);
    assert!(row.violation_steps_mean_ci95.is_some());
}

#[test]
fn a_worlds_figures_are_summarised_as_shares_and_means_with_their_intervals() {
    use btc::world::{FigureKind, FigureSpec};
    static FIGURES: [FigureSpec; 2] = [
        FigureSpec {
            name: "found_it",
            kind: FigureKind::Share,
            doc: "",
        },
        FigureSpec {
            name: "reward",
            kind: FigureKind::Mean,
            doc: "",
        },
    ];
    let ep = |found: f64, reward: f64| Episode {
        figures: vec![found, reward],
        ..Episode::default()
    };
    // Found in 3 of 4 (a share counts any value other than 0); rewards -1, 2, 3, 4: mean 2,
    // sample SD sqrt(14/3), so 2 +- 3.1824 * sqrt(14/3) / 2, not cut at 0.
    let eps = [ep(1.0, -1.0), ep(0.0, 2.0), ep(2.0, 3.0), ep(1.0, 4.0)];
    let row = summarise("c", &eps, &FIGURES);
    let [found, reward] = &row.figures[..] else {
        panic!("two figures: {:?}", row.figures)
    };
    assert_eq!(
        (found.name, found.kind, found.value),
        ("found_it", FigureKind::Share, 75.0)
    );
    assert_eq!(
        found.ci95,
        Some(wilson95(3, 4).map(|x| (x * 1000.0).round() / 1000.0))
    );
    assert_eq!((reward.name, reward.value), ("reward", 2.0));
    let half = 3.1824 * (14.0f64 / 3.0).sqrt() / 2.0;
    let [lo, hi] = reward.ci95.unwrap();
    assert!(
        close(lo, 2.0 - half, 1e-3) && close(hi, 2.0 + half, 1e-3),
        "{lo}-{hi}"
    );
    assert!(lo < 0.0);
    // One episode: a share has its interval, a mean has none; a world without figures has none.
    let row = summarise("c", &eps[..1], &FIGURES);
    assert_eq!(row.figures[1].ci95, None);
    assert!(row.figures[0].ci95.is_some());
    assert!(summarise("c", &eps, &[]).figures.is_empty());
    // The JSON row names them; a row without figures has no such field.
    let json = serde_json::to_value(summarise("c", &eps, &FIGURES)).unwrap();
    assert_eq!(json["figures"][0]["name"], "found_it");
    assert_eq!(json["figures"][0]["kind"], "share");
    assert!(serde_json::to_value(summarise("c", &eps, &[]))
        .unwrap()
        .get("figures")
        .is_none());
}
