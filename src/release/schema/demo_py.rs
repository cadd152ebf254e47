//! The keys a release's Python demo reads from a loaded `.npz`, found by scanning
//! its text (never by running it).

/// The string keys a Python script reads from a loaded npz, in first-seen order:
/// `data['k']`, `npz["k"]`, `f['k']` and `x.get('k')`. When the script binds
/// names to `np.load(…)` (`data = np.load(p)`, `with np.load(p) as f:`), only
/// reads from those names count; otherwise every such read does. The text is
/// only scanned (comments skipped), never run.
pub(crate) fn demo_script_keys(text: &str) -> Vec<String> {
    let lines: Vec<&str> = text.lines().map(strip_comment).collect();
    let mut bound: Vec<&str> = Vec::new();
    for line in &lines {
        let Some(at) = line.find("load(") else {
            continue;
        };
        let t = line.trim_start();
        if t.starts_with("with ") {
            if let Some((_, after)) = line[at..].split_once(" as ") {
                let name = ident_prefix(after.trim_start());
                if !name.is_empty() {
                    bound.push(name);
                }
            }
        } else if let Some(eq) = line[..at].rfind('=') {
            let before = &line[..eq];
            if !before.ends_with(['=', '!', '<', '>']) && !line[eq + 1..at].contains('=') {
                let name = ident_suffix(before.trim_end());
                if !name.is_empty() {
                    bound.push(name);
                }
            }
        }
    }
    let mut out: Vec<String> = Vec::new();
    for line in &lines {
        for (receiver, key) in subscripts(line) {
            if (bound.is_empty() || bound.contains(&receiver)) && !out.iter().any(|k| k == key) {
                out.push(key.to_string());
            }
        }
    }
    out
}

fn is_ident(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

fn ident_prefix(s: &str) -> &str {
    let end = s.find(|c: char| !is_ident(c)).unwrap_or(s.len());
    &s[..end]
}

fn ident_suffix(s: &str) -> &str {
    let start = s
        .char_indices()
        .rev()
        .find(|&(_, c)| !is_ident(c))
        .map_or(0, |(i, c)| i + c.len_utf8());
    &s[start..]
}

/// The line up to a `#` that is not inside a string literal.
fn strip_comment(line: &str) -> &str {
    let mut quote = None;
    for (i, c) in line.char_indices() {
        match (quote, c) {
            (None, '#') => return &line[..i],
            (None, '\'' | '"') => quote = Some(c),
            (Some(q), c) if c == q => quote = None,
            _ => {}
        }
    }
    line
}

/// A string literal at the start of `s` (after spaces): its text and the rest.
fn literal(s: &str) -> Option<(&str, &str)> {
    let s = s.trim_start();
    let q = s.chars().next().filter(|c| *c == '\'' || *c == '"')?;
    let body = &s[1..];
    let end = body.find(q)?;
    let key = &body[..end];
    (!key.is_empty() && !key.contains('\\')).then(|| (key, body[end + 1..].trim_start()))
}

/// `(receiver, key)` for every `receiver['key']` and `receiver.get('key'…` on a line.
fn subscripts(line: &str) -> Vec<(&str, &str)> {
    let mut out = Vec::new();
    for (i, _) in line.match_indices('[') {
        let receiver = ident_suffix(&line[..i]);
        if let (false, Some((key, rest))) = (receiver.is_empty(), literal(&line[i + 1..])) {
            if rest.starts_with(']') {
                out.push((receiver, key));
            }
        }
    }
    for (i, m) in line.match_indices(".get(") {
        let receiver = ident_suffix(&line[..i]);
        if let (false, Some((key, rest))) = (receiver.is_empty(), literal(&line[i + m.len()..])) {
            if rest.starts_with([',', ')']) {
                out.push((receiver, key));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn demo_script_keys_are_scanned_not_run() {
        let text = r#"
import numpy as np
cfg = {"path": "x"}
print(cfg['path'])            # not a loaded npz
data = np.load(p)
lm = data['lm'] ; box = data[ "box" ]
pose = data.get('pose', None)
# data['commented']
with np.load(q) as f:
    r = f["roll"]
    k = f[key]
"#;
        assert_eq!(demo_script_keys(text), ["lm", "box", "pose", "roll"]);
        // No np.load binding: every literal subscript counts.
        assert_eq!(demo_script_keys("x = d['a'] + e.get(\"b\")"), ["a", "b"]);
        assert!(demo_script_keys("print('hello [x]')").is_empty());
    }
}
