//! The README's Rust blocks are `examples/readme.rs` verbatim (which the test command
//! compiles and runs): a block changed in one place and not the other fails here.

mod common;

#[test]
fn readme_rust_blocks_are_the_example_verbatim() {
    let readme = std::fs::read_to_string(common::root().join("README.md")).unwrap();
    let example = std::fs::read_to_string(common::root().join("examples/readme.rs")).unwrap();
    let mut blocks = Vec::new();
    let mut rest = readme.as_str();
    while let Some(i) = rest.find("```rust\n") {
        let body = &rest[i + 8..];
        let end = body
            .find("```")
            .expect("an unclosed rust block in the README");
        blocks.push(body[..end].trim_end().to_string());
        rest = &body[end + 3..];
    }
    let region = example
        .split("// ---- end of the README blocks")
        .next()
        .unwrap();
    let parts: Vec<String> = region
        .split("    // ---- README block ")
        .skip(1)
        .map(|p| {
            p.lines()
                .skip(1)
                .map(|l| l.strip_prefix("    ").unwrap_or(l))
                .collect::<Vec<_>>()
                .join("\n")
                .trim_end()
                .to_string()
        })
        .collect();
    assert_eq!(
        blocks.len(),
        parts.len(),
        "README has {} Rust blocks, the example {}",
        blocks.len(),
        parts.len()
    );
    for (k, (b, p)) in blocks.iter().zip(&parts).enumerate() {
        assert_eq!(
            b,
            p,
            "README Rust block {} differs from examples/readme.rs",
            k + 1
        );
    }
}
