//! Joint-name sanitising for formats that restrict names.

use std::collections::HashSet;

/// Applies `fix` to every name and makes the results unique by appending `_2`, `_3`, …
pub(crate) fn sanitise_unique<'a>(
    names: impl IntoIterator<Item = &'a str>,
    fix: impl Fn(&str) -> String,
) -> Vec<String> {
    let mut used = HashSet::new();
    names
        .into_iter()
        .map(|name| {
            let base = fix(name);
            let mut candidate = base.clone();
            let mut k = 2;
            while !used.insert(candidate.clone()) {
                candidate = format!("{base}_{k}");
                k += 1;
            }
            candidate
        })
        .collect()
}

/// BVH names are single tokens: whitespace and braces become `_`.
pub(crate) fn bvh_name(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_whitespace() || c == '{' || c == '}' {
                '_'
            } else {
                c
            }
        })
        .collect()
}

/// USD prim names are identifiers: ASCII letters, digits and `_`, not starting with a digit.
pub(crate) fn usd_identifier(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert(0, '_');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sanitising() {
        assert_eq!(bvh_name("Left Up{Leg}"), "Left_Up_Leg_");
        assert_eq!(usd_identifier("mixamorig:Hips"), "mixamorig_Hips");
        assert_eq!(usd_identifier("1st"), "_1st");
        assert_eq!(usd_identifier("hüfte"), "h_fte");
        let names = sanitise_unique(["a b", "a_b", "a_b", "c"], bvh_name);
        assert_eq!(names, ["a_b", "a_b_2", "a_b_3", "c"]);
    }
}
