//! Scale-out (issue 17): the cost of `merge` against the number of runs of a campaign (10^3, 10^4,
//! 10^5 runs in 10 shards), apart from the runs themselves. The shards hold real separation samples
//! (the campaign's streams) and one real result of the 3 km law (24) case repeated: the merge reads,
//! checks (one campaign, every run exactly once) and writes the CSV, the summary and the CDF figure,
//! whose cost does not depend on the values. Run costs themselves are in `benches/studies.rs`
//! (Monte Carlo runs of the paper cases).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::path::{Path, PathBuf};
use tether_deploy::app::commands::campaign::{campaign, merge, stage_shard, Shard, ShardHeader};
use tether_deploy::app::io::FileSet;
use tether_deploy::app::studies::monte_carlo::{centre, sample, McResult, McRun};
use tether_deploy::app::studies::{run_case, Variant};
use tether_deploy::scenario::Scenario;

const SHARDS: usize = 10;

/// Write the `runs` runs of a campaign of the law (24) paper case as `SHARDS` shards into `dir`.
fn write_shards(dir: &Path, runs: usize) {
    let file = Path::new("paper-cases/chain_law24_fig5a.toml");
    let bytes = std::fs::read(file).unwrap();
    let sc = Scenario::load(file).unwrap();
    let cs = sc.chain().unwrap();
    let mut mc = cs.monte_carlo.expect("the paper case has [monte_carlo]");
    mc.runs = runs;
    let o = run_case(&cs.case, &Variant::Base, false).unwrap();
    let result = McResult {
        errors: o.errors,
        swing: o.swing,
        n_points: o.n_points,
        steps: o.steps,
    };
    let c = campaign(&sc.name, &bytes, &mc, &cs.case.spec.method.label());
    let mid = centre(&cs.case);
    let mut files = FileSet::new();
    for k in 0..SHARDS {
        let shard = Shard { k, n: SHARDS };
        let r = shard.range(runs);
        let header = ShardHeader {
            campaign: c.clone(),
            shard: k,
            shards: SHARDS,
            first: r.start,
            end: r.end,
        };
        let rs: Vec<McRun> = r
            .map(|index| McRun {
                index,
                sample: sample(&mc, mid, index).unwrap(),
                result: Ok(result),
            })
            .collect();
        stage_shard(&mut files, dir, &header, &rs).unwrap();
    }
    files.publish().unwrap();
}

fn bench_merge(c: &mut Criterion) {
    let mut g = c.benchmark_group("campaign_merge");
    g.sample_size(10);
    for runs in [1_000usize, 10_000, 100_000] {
        let root =
            std::env::temp_dir().join(format!("tether-bench-merge-{}-{runs}", std::process::id()));
        let shards = root.join("shards");
        std::fs::create_dir_all(&shards).unwrap();
        write_shards(&shards, runs);
        let out = root.join("out");
        g.bench_with_input(BenchmarkId::from_parameter(runs), &runs, |b, _| {
            b.iter(|| {
                let mut files = FileSet::new();
                let dirs: Vec<PathBuf> = vec![shards.clone()];
                merge(&mut files, &dirs, &out).unwrap();
                files.publish().unwrap();
            })
        });
        std::fs::remove_dir_all(&root).unwrap();
    }
    g.finish();
}

criterion_group!(benches, bench_merge);
criterion_main!(benches);
