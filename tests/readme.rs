//! The README against the data it quotes: its results block is exactly what
//! `voxgi bench --report benches/results` generates from the committed runs
//! (`benches/results/<device>/<scene>/bench.json`), every committed run names its device, commit
//! and date, every picture and file it links to exists, and it stays a users' page of at most
//! 300 lines. No GPU is needed.

use std::path::PathBuf;

use voxgi::bench::report::{BLOCK_END, BLOCK_START};
use voxgi::bench::{committed_runs, results_block};

/// The users' page stays short: the design lives in the module docs.
const README_MAX_LINES: usize = 300;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn readme() -> String {
    std::fs::read_to_string(root().join("README.md")).expect("README.md")
}

#[test]
fn the_results_block_is_generated_from_the_committed_runs() {
    let runs = committed_runs(&root().join("benches/results")).expect("benches/results");
    assert!(!runs.is_empty(), "no committed run under benches/results");
    for run in &runs {
        for field in ["device", "commit", "date", "scene"] {
            let value = run.report.get(field).and_then(|v| v.as_str()).unwrap_or_default();
            assert!(!value.is_empty() && value != "unknown", "{}: {field} missing", run.folder);
        }
    }
    let expected = results_block(&runs).expect("a results block from the committed runs");
    let readme = readme();
    let start = readme.find(BLOCK_START).expect("the README's results block starts with its marker");
    let end = readme[start..].find(BLOCK_END).expect("and ends with its marker") + start + BLOCK_END.len();
    let quoted = format!("{}\n", &readme[start..end]);
    if quoted != expected {
        let first_difference = quoted.lines().zip(expected.lines()).find(|(a, b)| a != b);
        panic!(
            "the README's results differ from benches/results (regenerate with `voxgi bench --report \
             benches/results`); first differing line: {first_difference:?}"
        );
    }
}

#[test]
fn the_readme_is_a_short_page_whose_links_exist() {
    let readme = readme();
    let lines = readme.lines().count();
    assert!(lines <= README_MAX_LINES, "README.md has {lines} lines, at most {README_MAX_LINES}");
    let mut rest = readme.as_str();
    let mut checked = 0;
    while let Some(open) = rest.find("](") {
        rest = &rest[open + 2..];
        let target = &rest[..rest.find(')').expect("a link's closing parenthesis")];
        if !target.contains("://") && !target.starts_with('#') {
            assert!(root().join(target).exists(), "README links to {target}, which is not there");
            checked += 1;
        }
    }
    assert!(checked >= 3, "the README's pictures were not found ({checked} links checked)");
}
