//! Text from the release (file names, CSV fields, keys) is untrusted: before it is
//! printed in a table or a message it is escaped and bounded here, the one rule every
//! layer uses (re-exported as [`crate::render::escape`]). It uses no other module.

/// Most characters of one untrusted value (a name or CSV field from the release)
/// shown in a table or message.
pub const MAX_SHOWN_CHARS: usize = 200;

/// Untrusted text made safe to print: control characters (ESC sequences that
/// would retitle or clear a terminal, newlines, NUL…) shown escaped (`\u{1b}`),
/// and cut to [`MAX_SHOWN_CHARS`] characters with `…`.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len().min(4 * MAX_SHOWN_CHARS));
    for (i, c) in s.chars().enumerate() {
        if i == MAX_SHOWN_CHARS {
            out.push('…');
            break;
        }
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}
