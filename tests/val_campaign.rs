//! Monte Carlo campaigns in shards (`monte-carlo --shard K/N`, `merge`): any split merges into the
//! single-process outputs byte for byte; a campaign killed part-way and resubmitted completes with
//! nothing lost or counted twice; shards of another campaign or covering runs twice are refused.
//! (The same on a real SLURM cluster: `tests/cluster_slurm.rs`.)

mod common;

use std::path::Path;
use std::process::Command;

fn tether(args: &[&str]) -> (bool, String, String) {
    let o = Command::new(common::bin()).args(args).output().unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn shards(s: &Path, out: &Path, n: usize) {
    for k in 0..n {
        let (ok, _, err) = tether(&[
            "monte-carlo",
            s.to_str().unwrap(),
            "--shard",
            &format!("{k}/{n}"),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(ok, "shard {k}/{n}: {err}");
    }
}

#[test]
fn val_campaign_any_split_merges_to_the_single_run_byte_for_byte() {
    let dir = common::tmp("val_campaign_split");
    let s = common::campaign_scenario(&dir);
    let single = dir.join("single");
    let (ok, _, err) = tether(&[
        "monte-carlo",
        s.to_str().unwrap(),
        "--out",
        single.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let want = common::mc_outputs(&single);
    for n in [1, 3, 5, 12] {
        let out = dir.join(format!("shards_{n}"));
        shards(&s, &out, n);
        let (ok, text, err) = tether(&["merge", out.to_str().unwrap()]);
        assert!(ok, "merge of {n}: {err}");
        assert!(text.contains("merged 12 runs"), "{text}");
        for ((ext, a), (_, b)) in want.iter().zip(common::mc_outputs(&out)) {
            assert!(
                a == &b,
                "N = {n}: the merged {ext} differs from the single run's"
            );
        }
    }
    // the merge can collect shards from several folders
    let (a, b) = (dir.join("part_a"), dir.join("part_b"));
    for (k, d) in [(0, &a), (1, &b), (2, &b)] {
        let (ok, _, err) = tether(&[
            "monte-carlo",
            s.to_str().unwrap(),
            "--shard",
            &format!("{k}/3"),
            "--out",
            d.to_str().unwrap(),
        ]);
        assert!(ok, "{err}");
    }
    let m = dir.join("merged");
    let (ok, _, err) = tether(&[
        "merge",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--out",
        m.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(want == common::mc_outputs(&m));
}

#[test]
fn val_campaign_killed_and_resubmitted_completes_once() {
    let dir = common::tmp("val_campaign_resubmit");
    let s = common::campaign_scenario(&dir);
    let single = dir.join("single");
    assert!(
        tether(&[
            "monte-carlo",
            s.to_str().unwrap(),
            "--out",
            single.to_str().unwrap()
        ])
        .0
    );
    let out = dir.join("shards");
    shards(&s, &out, 4);
    // a task killed while publishing leaves a temporary file and no shard; another was cut short
    // (a truncated file, as a full disk would leave)
    let f2 = out.join("campaign_monte_carlo.shard-2-of-4.jsonl");
    std::fs::remove_file(&f2).unwrap();
    std::fs::write(
        out.join(".campaign_monte_carlo.shard-2-of-4.jsonl.4294967295-0.tmp.jsonl"),
        b"{partial",
    )
    .unwrap();
    let f1 = out.join("campaign_monte_carlo.shard-1-of-4.jsonl");
    let text = std::fs::read_to_string(&f1).unwrap();
    let cut: String = text.lines().take(2).map(|l| format!("{l}\n")).collect();
    std::fs::write(&f1, cut).unwrap();
    // the merge refuses the incomplete campaign and writes nothing
    let (ok, _, err) = tether(&["merge", out.to_str().unwrap()]);
    assert!(
        !ok && (err.contains("no shard") || err.contains("incomplete")),
        "{err}"
    );
    assert!(!out.join("campaign_monte_carlo.csv").exists());
    // resubmitting every shard reruns the two missing ones only
    let mut reran = Vec::new();
    for k in 0..4 {
        let (ok, text, err) = tether(&[
            "monte-carlo",
            s.to_str().unwrap(),
            "--shard",
            &format!("{k}/4"),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(ok, "{err}");
        if !text.contains("already complete") {
            reran.push(k);
        }
    }
    assert_eq!(reran, vec![1, 2]);
    let (ok, _, err) = tether(&["merge", out.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(common::mc_outputs(&single) == common::mc_outputs(&out));
    // no temporary file is left
    let left: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn val_campaign_merge_refuses_mixed_or_overlapping_shards() {
    let dir = common::tmp("val_campaign_refuse");
    let s = common::campaign_scenario(&dir);
    // shards of two splits in one folder: runs counted twice
    let out = dir.join("mixed");
    shards(&s, &out, 2);
    shards(&s, &out, 3);
    let (ok, _, err) = tether(&["merge", out.to_str().unwrap()]);
    assert!(!ok && err.contains("repeats runs"), "{err}");
    // a shard of another campaign (another seed)
    let other = dir.join("other");
    shards(&s, &other, 2);
    let (ok, _, err) = tether(&[
        "monte-carlo",
        s.to_str().unwrap(),
        "--seed",
        "99",
        "--shard",
        "1/2",
        "--out",
        dir.join("seed99").to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    std::fs::remove_file(other.join("campaign_monte_carlo.shard-1-of-2.jsonl")).unwrap();
    std::fs::copy(
        dir.join("seed99/campaign_monte_carlo.shard-1-of-2.jsonl"),
        other.join("campaign_monte_carlo.shard-1-of-2.jsonl"),
    )
    .unwrap();
    let (ok, _, err) = tether(&["merge", other.to_str().unwrap()]);
    assert!(!ok && err.contains("another campaign"), "{err}");
    // bad --shard values are clean errors
    for bad in ["4/4", "1/0", "x/2", "3"] {
        let (ok, _, err) = tether(&["monte-carlo", s.to_str().unwrap(), "--shard", bad]);
        assert!(!ok && err.contains("--shard"), "{bad}: {err}");
    }
}

#[test]
fn val_campaign_gnu_parallel_recipe() {
    // cluster/parallel/campaign.sh with 3 shards, 2 at a time, on this machine (GNU parallel from
    // Debian's `parallel`, which .ci/run installs); skipped, saying so, where it is not installed
    if Command::new("parallel").arg("--version").output().is_err() {
        eprintln!("GNU parallel is not installed: the parallel recipe test is skipped");
        return;
    }
    let dir = common::tmp("val_campaign_parallel");
    let s = common::campaign_scenario(&dir);
    let single = dir.join("single");
    assert!(
        tether(&[
            "monte-carlo",
            s.to_str().unwrap(),
            "--out",
            single.to_str().unwrap()
        ])
        .0
    );
    let out = dir.join("parallel");
    let o = Command::new(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cluster/parallel/campaign.sh"),
    )
    .arg(&s)
    .arg(&out)
    .arg("3")
    .arg("2")
    .env("TETHER_DEPLOY", common::bin())
    .env("PARALLEL_HOME", dir.join("parallel_home"))
    .output()
    .unwrap();
    assert!(
        o.status.success(),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(common::mc_outputs(&single) == common::mc_outputs(&out));
}
