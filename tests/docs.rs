//! The repository stands alone: every relative link of its Markdown pages
//! (README, ARCHITECTURE, CHANGELOG, `docs/`, the folders' READMEs) names
//! a file or folder that exists, and neither those pages nor the sources'
//! comments cite a path outside the repository (the method is
//! `docs/method.md`, this machine's facts `docs/platform.md`).

use std::path::{Path, PathBuf};

mod support;

use support::root;

/// Folders not ours: copies of other projects, builds, installs.
const NOT_OURS: [&str; 7] = [
    "target",
    "third_party",
    "third_party_patches",
    "vendor",
    ".venv",
    ".git",
    "runs",
];

/// Every file below `dir` whose name ends with one of `exts`, outside the
/// folders of [`NOT_OURS`].
fn files(dir: &Path, exts: &[&str], out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        let name = e.file_name().to_string_lossy().into_owned();
        if p.is_dir() {
            if !NOT_OURS.contains(&name.as_str()) && !name.starts_with('.') {
                files(&p, exts, out);
            }
        } else if exts.iter().any(|x| name.ends_with(x)) {
            out.push(p);
        }
    }
}

/// The targets of the inline links `[text](target)` of a Markdown text,
/// with their line numbers; code spans and fenced blocks are skipped.
fn links(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut fenced = false;
    for (n, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced {
            continue;
        }
        // Outside `code spans` only.
        let prose: String = line
            .split('`')
            .enumerate()
            .filter(|(i, _)| i % 2 == 0)
            .map(|(_, s)| s)
            .collect::<Vec<_>>()
            .join(" ");
        let mut rest = prose.as_str();
        while let Some(i) = rest.find("](") {
            rest = &rest[i + 2..];
            let Some(end) = rest.find(')') else { break };
            let target = rest[..end].split_whitespace().next().unwrap_or("");
            out.push((n + 1, target.to_owned()));
            rest = &rest[end..];
        }
    }
    out
}

#[test]
fn every_relative_link_of_the_markdown_pages_names_a_file_that_exists() {
    let mut pages = Vec::new();
    files(&root(), &[".md"], &mut pages);
    assert!(
        pages.iter().any(|p| p.ends_with("README.md")),
        "no pages found under {}",
        root().display()
    );
    let mut broken = Vec::new();
    for page in &pages {
        let text = std::fs::read_to_string(page).expect("page");
        for (line, target) in links(&text) {
            if target.is_empty()
                || target.starts_with('#')
                || target.contains("://")
                || target.starts_with("mailto:")
            {
                continue;
            }
            let path = target.split('#').next().unwrap_or("");
            let resolved = page.parent().expect("folder").join(path);
            if !resolved.exists() {
                broken.push(format!(
                    "{}:{line}: {target}",
                    page.strip_prefix(root()).unwrap_or(page).display()
                ));
            }
        }
    }
    assert!(
        broken.is_empty(),
        "links to nothing:\n{}",
        broken.join("\n")
    );
}

/// How a citation of a file outside the repository looks (put together
/// here so that this file does not match itself).
fn outside_citations() -> Vec<String> {
    let up = "..";
    vec![
        format!("{up}/shared"),
        "/work/shared".to_owned(),
        format!("{}.md", "SPEC"),
        format!("{}.md", "PLATFORM"),
        format!("{} section", "SPEC"),
        format!("{} Revisions", "SPEC"),
        format!("{}'s", "SPEC"),
        format!("the {}", "SPEC"),
    ]
}

/// `SPEC 7.3`, `SPEC 6:` and the like: the spec's section by number.
fn cites_a_numbered_section(line: &str) -> bool {
    line.match_indices("SPEC ").any(|(i, _)| {
        line[i + 5..]
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_digit())
    })
}

#[test]
fn no_page_or_source_comment_cites_a_file_outside_the_repository() {
    let mut sources = Vec::new();
    files(
        &root(),
        &[".md", ".rs", ".sh", ".py", ".yaml", ".toml", ".xml", ".txt"],
        &mut sources,
    );
    let this = root().join("tests/docs.rs");
    // The machine's loopback-only tool is looked for beside the
    // repository: a place it runs, not a document it cites.
    let loopback = root().join("launch_scripts/loopback.sh");
    let patterns = outside_citations();
    let mut found = Vec::new();
    for file in sources.iter().filter(|f| **f != this) {
        let Ok(text) = std::fs::read_to_string(file) else {
            continue;
        };
        for (n, line) in text.lines().enumerate() {
            if *file == loopback && line.contains("tools/loopback-only") {
                continue;
            }
            if patterns.iter().any(|p| line.contains(p.as_str())) || cites_a_numbered_section(line)
            {
                found.push(format!(
                    "{}:{}: {}",
                    file.strip_prefix(root()).unwrap_or(file).display(),
                    n + 1,
                    line.trim()
                ));
            }
        }
    }
    assert!(
        found.is_empty(),
        "citations of files outside the repository ({} lines; the method is docs/method.md, \
         this machine's facts docs/platform.md):\n{}",
        found.len(),
        found.join("\n")
    );
}

#[test]
fn the_link_reader_finds_links_outside_code_only() {
    let text = "see [a](docs/a.md) and `[b](no.md)`\n```\n[c](no.md)\n```\n[d](x.md#y)";
    let got: Vec<String> = links(text).into_iter().map(|(_, t)| t).collect();
    assert_eq!(got, vec!["docs/a.md", "x.md#y"]);
    assert!(cites_a_numbered_section("as in SPEC 7.3, the"));
    assert!(!cites_a_numbered_section("parse(&SPEC, argv)"));
}
