//! The campaign recipe on a real SLURM: `cluster/slurm/submit-campaign.sh --wait` submits a job array of
//! shards and a merge job (`--dependency=afterok`) to a single-node cluster started by
//! `cluster/slurm/local-cluster.sh` (Debian's slurm-wlm and munge), and the merged outputs must equal the
//! single-process run byte for byte. Then a failing task: the array's exit code is the task's, the merge
//! does not run, and resubmitting after the cause is gone completes the campaign.
//!
//! Uses the cluster of `$SLURM_CONF` when set (`.ci/run` starts one); otherwise installs and starts one
//! in a temporary folder and stops it (by its PIDs) at the end. Skipped with `TETHER_SKIP_SLURM=1` (where
//! SLURM cannot be installed: not root, not Debian), which it says on stderr.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A cluster this test started: stopped when dropped.
struct OwnCluster(PathBuf);

impl Drop for OwnCluster {
    fn drop(&mut self) {
        let _ = Command::new(repo().join("cluster/slurm/local-cluster.sh"))
            .arg("stop")
            .arg(&self.0)
            .status();
    }
}

/// The SLURM_CONF to use, and the cluster to stop afterwards if this test started it.
fn cluster() -> Option<(String, Option<OwnCluster>)> {
    if std::env::var("TETHER_SKIP_SLURM").as_deref() == Ok("1") {
        eprintln!("TETHER_SKIP_SLURM=1: the SLURM integration test is skipped");
        return None;
    }
    if let Ok(conf) = std::env::var("SLURM_CONF") {
        return Some((conf, None));
    }
    let lc = repo().join("cluster/slurm/local-cluster.sh");
    let st = Command::new(&lc).arg("install").status().unwrap();
    assert!(
        st.success(),
        "local-cluster.sh install failed (set TETHER_SKIP_SLURM=1 where SLURM cannot be installed)"
    );
    let dir = common::tmp("cluster_slurm_daemons");
    std::fs::create_dir_all(&dir).unwrap();
    let own = OwnCluster(dir.clone());
    let st = Command::new(&lc).arg("start").arg(&dir).status().unwrap();
    assert!(st.success(), "local-cluster.sh start failed");
    Some((dir.join("slurm.conf").display().to_string(), Some(own)))
}

fn submit(conf: &str, scenario: &Path, out: &Path, n: usize) -> (i32, String, String) {
    let o = Command::new("timeout")
        .arg("300")
        .arg(repo().join("cluster/slurm/submit-campaign.sh"))
        .arg("--wait")
        .arg(scenario)
        .arg(out)
        .arg(n.to_string())
        .env("SLURM_CONF", conf)
        .env("TETHER_DEPLOY", common::bin())
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn cluster_slurm_array_and_merge_equal_the_single_run() {
    let Some((conf, _own)) = cluster() else {
        return;
    };
    let dir = common::tmp("cluster_slurm_campaign");
    let s = common::campaign_scenario(&dir);
    let single = dir.join("single");
    let o = Command::new(common::bin())
        .args([
            "monte-carlo",
            s.to_str().unwrap(),
            "--out",
            single.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = dir.join("slurm");
    let (code, text, err) = submit(&conf, &s, &out, 4);
    assert_eq!(code, 0, "{text}\n{err}");
    assert!(
        text.contains("array job") && text.contains("merge job"),
        "{text}"
    );
    assert!(
        common::mc_outputs(&single) == common::mc_outputs(&out),
        "the SLURM campaign's outputs differ from the single run's"
    );

    // a failing task: a scenario that cannot be read by the tasks (removed after the single run's copy)
    let broken = dir.join("broken");
    std::fs::create_dir_all(&broken).unwrap();
    let s2 = broken.join("campaign.toml");
    std::fs::copy(&s, &s2).unwrap();
    let out2 = dir.join("slurm_failing");
    // shard 0 completes first on its own; then the file is made unreadable for the array
    let o = Command::new(common::bin())
        .args([
            "monte-carlo",
            s2.to_str().unwrap(),
            "--shard",
            "0/4",
            "--out",
            out2.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success());
    std::fs::write(&s2, "not a scenario").unwrap();
    let (code, _, err) = submit(&conf, &s2, &out2, 4);
    assert_ne!(code, 0, "a failing array must fail the campaign: {err}");
    assert!(
        !out2.join("campaign_monte_carlo.csv").exists(),
        "no merge after a failed task"
    );
    // the cause fixed, the resubmitted campaign completes, shard 0 kept as it was
    std::fs::copy(&s, &s2).unwrap();
    let (code, text, err) = submit(&conf, &s2, &out2, 4);
    assert_eq!(code, 0, "{text}\n{err}");
    assert!(common::mc_outputs(&single) == common::mc_outputs(&out2));
    let log0: String = std::fs::read_dir(&out2)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().ends_with("_0.out"))
        .map(|e| std::fs::read_to_string(e.path()).unwrap_or_default())
        .collect();
    assert!(
        log0.contains("already complete"),
        "shard 0 is not rerun: {log0}"
    );
}
