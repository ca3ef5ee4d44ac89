//! The README's result tables are the committed reports' own rows, not copies that drift: every
//! row of Table 3 and of the mission table in "Reproducing the paper" is a line of
//! `docs/experiment/table3.md`, every row of the ablation in "The mission" is a line of
//! `docs/experiment/mission/ablation_100k.md`, and every row of "The mission in other pools" is
//! a line of one of the held-out evaluations in `docs/experiment/worlds/`.

use std::path::Path;

fn read(rel: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(rel))
        .unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// The lines of the README section that starts with `heading`, up to the next `## `.
fn section(readme: &str, heading: &str) -> Vec<String> {
    let start = readme
        .find(heading)
        .unwrap_or_else(|| panic!("README has no {heading:?}"));
    let rest = &readme[start + heading.len()..];
    let end = rest.find("\n## ").unwrap_or(rest.len());
    rest[..end].lines().map(str::to_owned).collect()
}

fn check(rows: &[String], doc: &str, doc_name: &str) {
    let lines: Vec<&str> = doc.lines().collect();
    assert!(!rows.is_empty(), "no table rows found for {doc_name}");
    for row in rows {
        assert!(
            lines.contains(&row.as_str()),
            "README row not in {doc_name}:\n{row}"
        );
    }
}

#[test]
fn readme_tables_are_the_committed_reports_rows() {
    let readme = read("README.md");
    let paper: Vec<String> = section(&readme, "## Reproducing the paper")
        .into_iter()
        .filter(|l| l.starts_with('|') && l.matches('|').count() >= 6 && !l.contains("!["))
        .collect();
    assert!(
        paper.iter().any(|l| l.starts_with("| | ours, hybrid")),
        "{paper:?}"
    );
    check(
        &paper,
        &read("docs/experiment/table3.md"),
        "docs/experiment/table3.md",
    );

    let ablation: Vec<String> = section(&readme, "## The mission")
        .into_iter()
        .filter(|l| l.starts_with("| paper") || l.starts_with("| mission"))
        .collect();
    assert!(ablation.len() >= 5, "{ablation:?}");
    check(
        &ablation,
        &read("docs/experiment/mission/ablation_100k.md"),
        "docs/experiment/mission/ablation_100k.md",
    );

    let worlds: Vec<String> = section(&readme, "## The mission in other pools")
        .into_iter()
        .filter(|l| {
            l.starts_with("| world:")
                || l.starts_with("| default pool")
                || l.starts_with("| **all**")
        })
        .collect();
    assert!(worlds.len() >= 4, "{worlds:?}");
    let held_out = read("docs/experiment/worlds/held_out_worlds/evaluation.md")
        + &read("docs/experiment/worlds/held_out_default/evaluation.md");
    check(
        &worlds,
        &held_out,
        "docs/experiment/worlds/held_out_*/evaluation.md",
    );
}
