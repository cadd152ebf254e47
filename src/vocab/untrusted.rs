//! Text from the release (file names, CSV fields, keys) is untrusted: before it is
//! printed in a table or a message it is escaped and bounded here, the one rule every
//! layer uses (re-exported as [`crate::render::escape`]). It uses no other module.

/// Most characters of one untrusted value (a name or CSV field from the release)
/// shown in a table or message.
pub const MAX_SHOWN_CHARS: usize = 200;

/// True for a character untrusted text may not put on a terminal as it is:
/// a control character (ESC sequences that retitle or clear a terminal, BEL,
/// NUL, line breaks…), a bidirectional override, embedding or isolate
/// (U+202A–U+202E, U+2066–U+2069: `bidi\u{202e}gpj.exe` shows as
/// `bidiexe.jpg`), or another invisible format character (Unicode category
/// Cf: zero-width spaces and joiners, marks, the BOM, tags) or line and
/// paragraph separator (U+2028, U+2029).
pub fn is_unsafe_char(c: char) -> bool {
    c.is_control()
        || matches!(
            c,
            '\u{ad}'
                | '\u{600}'..='\u{605}'
                | '\u{61c}'
                | '\u{6dd}'
                | '\u{70f}'
                | '\u{890}'..='\u{891}'
                | '\u{8e2}'
                | '\u{180e}'
                | '\u{200b}'..='\u{200f}'
                | '\u{2028}'..='\u{202e}'
                | '\u{2060}'..='\u{2064}'
                | '\u{2066}'..='\u{206f}'
                | '\u{feff}'
                | '\u{fff9}'..='\u{fffb}'
                | '\u{110bd}'
                | '\u{110cd}'
                | '\u{13430}'..='\u{1343f}'
                | '\u{1bca0}'..='\u{1bca3}'
                | '\u{1d173}'..='\u{1d17a}'
                | '\u{e0001}'
                | '\u{e0020}'..='\u{e007f}'
        )
}

/// Untrusted text made safe to print: every [`is_unsafe_char`] shown
/// escaped (`\u{1b}`, `\u{202e}`), and cut to [`MAX_SHOWN_CHARS`]
/// characters with `…`. The one escaping of release text in messages,
/// tables, Markdown and (on a terminal) CSV and `sha256sum` output.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len().min(4 * MAX_SHOWN_CHARS));
    for (i, c) in s.chars().enumerate() {
        if i == MAX_SHOWN_CHARS {
            out.push('…');
            break;
        }
        push_safe(&mut out, c);
    }
    out
}

/// Push `c` onto `out`, escaped when it is [`is_unsafe_char`].
pub fn push_safe(out: &mut String, c: char) {
    if is_unsafe_char(c) {
        out.extend(c.escape_default());
    } else {
        out.push(c);
    }
}
