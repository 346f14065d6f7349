//! The Rust blocks of README.md and of every page of docs/ are `examples/readme.rs`
//! verbatim (which the test command compiles and runs): each block of the example is
//! marked `// ---- from PAGE`, and a page's Rust code blocks are, in order, the example's
//! blocks for that page. A block changed in one place and not the other fails here
//! (`python3 tools/readme_rust_blocks.py` copies the example's blocks into the pages).

mod common;

use std::collections::BTreeMap;

const START: &str = "// ---- from ";
const END: &str = "// ---- end of the documentation blocks";

/// README.md, then every page of docs/ in name order, relative to the root.
fn pages() -> Vec<String> {
    let mut docs: Vec<String> = std::fs::read_dir(common::root().join("docs"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|name| name.ends_with(".md"))
        .map(|name| format!("docs/{name}"))
        .collect();
    docs.sort();
    std::iter::once("README.md".to_string())
        .chain(docs)
        .collect()
}

/// The bodies of a page's Rust code blocks (fenced `rust`), in order.
fn page_blocks(text: &str) -> Vec<String> {
    let mut blocks = Vec::new();
    let mut rest = text;
    while let Some(i) = rest.find("```rust\n") {
        let body = &rest[i + 8..];
        let end = body.find("```").expect("an unclosed rust block");
        blocks.push(body[..end].trim_end().to_string());
        rest = &body[end + 3..];
    }
    blocks
}

/// The example's blocks as (page, body), one indentation level removed, in order.
fn example_blocks(example: &str) -> Vec<(String, String)> {
    let mut blocks: Vec<(String, Vec<&str>)> = Vec::new();
    let mut ended = false;
    for line in example.lines() {
        let trimmed = line.trim();
        if trimmed.starts_with(END) {
            ended = true;
            break;
        }
        if let Some(page) = trimmed.strip_prefix(START) {
            blocks.push((page.trim().to_string(), Vec::new()));
        } else if let Some((_, body)) = blocks.last_mut() {
            body.push(line.strip_prefix("    ").unwrap_or(line));
        }
    }
    assert!(ended, "examples/readme.rs has no `{END}` marker");
    blocks
        .into_iter()
        .map(|(page, body)| {
            (
                page,
                body.join("\n").trim_matches('\n').trim_end().to_string(),
            )
        })
        .collect()
}

#[test]
fn documentation_rust_blocks_are_the_example_verbatim() {
    let example = std::fs::read_to_string(common::root().join("examples/readme.rs")).unwrap();
    let mut by_page: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for page in pages() {
        by_page.insert(page, Vec::new());
    }
    for (page, body) in example_blocks(&example) {
        by_page
            .get_mut(&page)
            .unwrap_or_else(|| panic!("examples/readme.rs has a block for {page:?}, not a page"))
            .push(body);
    }
    assert!(
        !by_page["README.md"].is_empty(),
        "examples/readme.rs has no block for README.md"
    );
    for (page, want) in &by_page {
        let text = std::fs::read_to_string(common::root().join(page)).unwrap();
        let have = page_blocks(&text);
        assert_eq!(
            have.len(),
            want.len(),
            "{page} has {} Rust blocks, examples/readme.rs {} for it",
            have.len(),
            want.len()
        );
        for (k, (h, w)) in have.iter().zip(want).enumerate() {
            assert_eq!(
                h,
                w,
                "{page}: Rust block {} differs from examples/readme.rs",
                k + 1
            );
        }
    }
}
