//! Glob patterns over joint names (`locked_joints`, `keep_joints`): `*` matches any run
//! of characters (none included), `?` any one character, `[abc]` one of the characters
//! listed, `[a-z]` one in the range, `[!abc]` (or `[^abc]`) one not listed; every other
//! character matches itself. A hand-written matcher (no crate): names are short and the
//! three forms are all the loaders need. An unclosed `[` matches itself.

/// `true` when `pattern` has a glob metacharacter (`*`, `?` or `[`): a pattern without
/// one is an exact name.
pub(crate) fn is_pattern(pattern: &str) -> bool {
    pattern.contains(['*', '?', '['])
}

/// `true` when the whole of `name` matches `pattern`.
pub(crate) fn matches(pattern: &str, name: &str) -> bool {
    let p: Vec<char> = pattern.chars().collect();
    let n: Vec<char> = name.chars().collect();
    // Iterative matching with one backtrack point, the last `*` (linear in practice,
    // O(|p|·|n|) at worst: no exponential blow-up on `a*a*a*…`).
    let (mut pi, mut ni) = (0, 0);
    let mut star: Option<(usize, usize)> = None;
    while ni < n.len() {
        if pi < p.len() {
            match p[pi] {
                '*' => {
                    star = Some((pi, ni));
                    pi += 1;
                    continue;
                }
                '?' => {
                    pi += 1;
                    ni += 1;
                    continue;
                }
                '[' => {
                    if let Some((hit, len)) = class(&p[pi..], n[ni]) {
                        if hit {
                            pi += len;
                            ni += 1;
                            continue;
                        }
                    } else if n[ni] == '[' {
                        pi += 1;
                        ni += 1;
                        continue;
                    }
                }
                c if c == n[ni] => {
                    pi += 1;
                    ni += 1;
                    continue;
                }
                _ => {}
            }
        }
        // A mismatch: let the last `*` take one more character, or fail.
        match star {
            Some((sp, sn)) => {
                pi = sp + 1;
                ni = sn + 1;
                star = Some((sp, sn + 1));
            }
            None => return false,
        }
    }
    p[pi..].iter().all(|&c| c == '*')
}

/// The character class at the start of `p` (`p[0] == '['`): whether `c` is in it and the
/// class's length in characters; `None` when the `[` is not closed.
fn class(p: &[char], c: char) -> Option<(bool, usize)> {
    let mut i = 1;
    let negated = matches!(p.get(i), Some('!' | '^'));
    if negated {
        i += 1;
    }
    let mut hit = false;
    let mut first = true;
    while i < p.len() {
        // A `]` right after the opening (or the negation) is a member, not the end.
        if p[i] == ']' && !first {
            return Some((hit != negated, i + 1));
        }
        first = false;
        if i + 2 < p.len() && p[i + 1] == '-' && p[i + 2] != ']' {
            hit |= (p[i]..=p[i + 2]).contains(&c);
            i += 3;
        } else {
            hit |= p[i] == c;
            i += 1;
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::matches;

    #[test]
    fn the_three_forms() {
        assert!(matches("gripper_*", "gripper_left_joint"));
        assert!(matches("gripper_*", "gripper_"));
        assert!(!matches("gripper_*", "arm_gripper_joint"));
        assert!(matches("*_joint", "arm_1_joint"));
        assert!(matches("arm_?_joint", "arm_7_joint"));
        assert!(!matches("arm_?_joint", "arm_10_joint"));
        assert!(matches("arm_[1-4]_joint", "arm_3_joint"));
        assert!(!matches("arm_[1-4]_joint", "arm_5_joint"));
        assert!(matches("arm_[!1-4]_joint", "arm_5_joint"));
        assert!(matches("leg_[lr]*", "leg_right_3"));
        assert!(matches("[]]x", "]x"));
        assert!(matches("a[b", "a[b"));
        assert!(matches("*", ""));
        assert!(matches("a*b*c", "a__b__c"));
        assert!(!matches("a*b*c", "a__b__"));
        assert!(matches("exact", "exact") && !matches("exact", "exact2"));
        // No exponential backtracking.
        assert!(!matches(&"a*".repeat(30), &"a".repeat(29)));
    }
}
