//! The `v2` benchmark's smoke test, end to end through the CLI on a small
//! dataset: `simulate --version v2` writes the four splits (training, test,
//! validation, generalization: the route driven backwards), `realism`
//! measures it, and `eval` reports the shipped blob beside both
//! nearest-neighbour baselines, the flash-matched one no larger than the
//! blob, on the test and on the generalization split. The same commands as
//! `scripts/ship-v2.sh`, a few scans a traversal instead of a loop.

mod common;

use std::path::{Path, PathBuf};

use common::{ok, root};

fn blob() -> PathBuf {
    root().join("fixtures/models/micro.rlm")
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The names of `split`'s traversals in the dataset's world.json.
fn split(world: &serde_json::Value, split: &str) -> Vec<String> {
    world["traversals"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|t| t["split"] == split)
        .map(|t| t["name"].as_str().unwrap().to_owned())
        .collect()
}

/// The `all` row's mean translation error (m) of the column `key` in an
/// `eval --out` results.json.
fn all_mean(results: &serde_json::Value, key: &str) -> f64 {
    let all = results["rows"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["sequence"] == "all")
        .unwrap_or_else(|| panic!("no `all` row: {results}"));
    all[key]["mean_m"]
        .as_f64()
        .unwrap_or_else(|| panic!("no {key} in {all}"))
}

#[test]
fn v2_splits_realism_and_both_baselines() {
    let t = tempfile::tempdir().unwrap();
    let data = t.path().join("v2");
    let d = data.to_str().unwrap();
    ok(&[
        "simulate",
        "--out",
        d,
        "--version",
        "v2",
        "--traversals",
        "2",
        "--validation",
        "1",
        "--generalization",
        "1",
        "--scans",
        "10",
    ]);
    let world = json(&data.join("world.json"));
    let [train, test, val, gen] =
        ["train", "test", "validation", "generalization"].map(|s| split(&world, s));
    assert_eq!(
        [train.len(), test.len(), val.len(), gen.len()],
        [1, 1, 1, 1],
        "{world}"
    );

    // Realism: consecutive scans and same-place pairs across traversals.
    let seq = |s: &str| data.join(s).to_string_lossy().into_owned();
    let realism = ok(&["realism", &seq(&train[0]), &seq(&test[0]), "--pairs", "4"]);
    assert!(realism.contains("| pairs of |"), "{realism}");

    let model = blob();
    let model = model.to_str().unwrap();
    let blob_bytes = std::fs::metadata(model).unwrap().len() as f64;
    for (name, seqs) in [("test", &test), ("generalization", &gen)] {
        let out = t.path().join(name);
        let table = ok(&[
            "eval",
            "--model",
            model,
            "--data",
            d,
            "--seqs",
            &seqs[0],
            "--baseline-db",
            &train[0],
            "--flash-matched-val",
            &val[0],
            "--out",
            out.to_str().unwrap(),
        ]);
        for column in ["int8 mean", "NN baseline mean", "NN flash-matched mean"] {
            assert!(table.contains(column), "{name}: no {column} in\n{table}");
        }
        let results = json(&out.join("results.json"));
        for key in ["int8", "nn", "nn_flash"] {
            let m = all_mean(&results, key);
            assert!(m.is_finite() && m >= 0.0, "{name} {key}: {m}");
        }
        // The flash-matched database is no larger than the blob, and costs
        // fewer operations a query than the full one.
        let flash = &results["nn_flash_matched"];
        let bytes = flash["cost"]["database_bytes"].as_f64().unwrap();
        assert!(bytes > 0.0 && bytes <= blob_bytes, "{flash}");
        let full = &results["nn_baseline_cost"];
        assert!(
            flash["cost"]["macs"].as_f64().unwrap() < full["macs"].as_f64().unwrap(),
            "{flash} {full}"
        );
        assert!(out.join("error-cdf.png").is_file());
    }
}
