//! The front door and publishing: the README (short, dated figures, no path outside the
//! repository), and the publishing workflow (`.github/workflows/pages.yml`, run by a hosting CI, not here)
//! builds the site with the command the test command builds it with, and publishes the
//! directory that build writes and `quadflat serve` serves.

fn read(path: &str) -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../").to_string() + path).unwrap()
}

#[test]
fn the_pages_workflow_builds_dist_as_the_test_command_does() {
    let workflow = read(".github/workflows/pages.yml");
    let test_command = read("tests/run.sh");
    let build = "bash web/build.sh";
    assert!(test_command.contains(build), "the test command no longer builds the site with `{build}`");
    let runs: Vec<&str> =
        workflow.lines().filter_map(|l| l.trim().strip_prefix("run: ")).filter(|r| r.contains("web/")).collect();
    assert_eq!(runs, [build], "the workflow's site build: {runs:?}");
    assert!(workflow.contains("path: dist"), "the workflow publishes another directory");
    // The build writes dist/, which `quadflat serve` serves by default.
    assert!(read("web/build.sh").contains("dist"));
    let (code, out, _) = quadflat_tests::cli(&["serve", "--help"]);
    assert_eq!(code, 0);
    assert!(out.contains("[default: dist]"), "{out}");
}

/// The README is the front door: short, no path outside the repository (a user's clone has
/// nothing beside it), and no timing without the date and the machine it was measured on.
#[test]
fn the_readme_is_short_stays_in_the_repository_and_dates_its_figures() {
    let readme = read("README.md");
    assert!(
        readme.lines().count() <= 200,
        "the README has {} lines: the book holds the detail",
        readme.lines().count()
    );
    for (i, line) in readme.lines().enumerate() {
        assert!(!line.contains("../") && !line.contains("/work/"), "README line {}: a path outside: {line}", i + 1);
    }
    for paragraph in readme.split("\n\n") {
        let timed = paragraph.split_whitespace().collect::<Vec<_>>().windows(2).any(|w| {
            w[0].chars().next().is_some_and(|c| c.is_ascii_digit())
                && ["min", "s", "ms", "µs", "steps/s"].contains(&w[1].trim_end_matches([',', '.', ';', ')']))
        });
        if timed {
            let dated = paragraph.as_bytes().windows(10).any(|w| {
                w.iter().enumerate().all(|(k, b)| if k == 4 || k == 7 { *b == b'-' } else { b.is_ascii_digit() })
            });
            assert!(dated && paragraph.contains("machine"), "a figure without its date and machine:\n{paragraph}");
        }
    }
    // Every chapter the README links to exists.
    for link in readme.split("](").skip(1).filter_map(|r| r.split(')').next()) {
        if !link.starts_with("http") {
            assert!(
                std::path::Path::new(&(concat!(env!("CARGO_MANIFEST_DIR"), "/../").to_string() + link)).exists(),
                "{link}"
            );
        }
    }
}

/// Every file of the repository the book names (`engine/…`, `app/…`, `tests/…`, `python/…`,
/// `web/…`, `docs/…` in code spans) exists: a chapter cannot point at a moved file.
#[test]
fn every_path_the_book_names_exists() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../").to_string();
    let mut chapters = Vec::new();
    for dir in ["docs/src", "docs/src/papers"] {
        for e in std::fs::read_dir(root.clone() + dir).unwrap().flatten() {
            if e.path().extension().is_some_and(|x| x == "md") {
                chapters.push(e.path());
            }
        }
    }
    assert!(chapters.len() >= 18, "{chapters:?}");
    let mut named = 0;
    for chapter in &chapters {
        let text = std::fs::read_to_string(chapter).unwrap();
        for span in text.split('`').skip(1).step_by(2) {
            let top = span.split('/').next().unwrap_or("");
            if span.contains('/')
                && !span.contains(' ')
                && ["engine", "app", "tests", "python", "web", "docs"].contains(&top)
                && !span.contains('*')
                && !span.contains("…")
            {
                assert!(
                    std::path::Path::new(&(root.clone() + span)).exists(),
                    "{}: `{span}` does not exist",
                    chapter.display()
                );
                named += 1;
            }
        }
    }
    assert!(named >= 60, "only {named} paths named");
}

/// The licence the manifests declare is the one the repository ships: both texts, each
/// the licence it names, every crate on the workspace's declaration.
#[test]
fn the_declared_licence_is_shipped_in_full() {
    let manifest = read("Cargo.toml");
    assert!(manifest.contains("license = \"MIT OR Apache-2.0\""), "the workspace's licence changed");
    let apache = read("LICENSE-APACHE");
    assert!(apache.contains("Apache License") && apache.contains("Version 2.0, January 2004"));
    assert!(apache.contains("END OF TERMS AND CONDITIONS") && apache.len() > 9000, "a shortened Apache-2.0 text");
    let mit = read("LICENSE-MIT");
    assert!(mit.starts_with("Copyright (c) ") && mit.contains("Permission is hereby granted, free of charge"));
    for krate in ["engine", "app", "web", "tests"] {
        let m = read(&format!("{krate}/Cargo.toml"));
        assert!(m.contains("license.workspace = true"), "{krate} declares another licence");
    }
    assert!(read("python/Cargo.toml").contains("license = \"MIT OR Apache-2.0\""));
    let readme = read("README.md");
    assert!(readme.contains("(LICENSE-MIT)") && readme.contains("(LICENSE-APACHE)"));
}
