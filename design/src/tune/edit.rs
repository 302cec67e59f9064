//! Replacing one value in the text of a TOML file, keeping everything else (comments, order,
//! spacing, the other tables) as it was: what `design tune` writes is the user's own file with
//! only the tuned weights changed.
//!
//! Only the plain form is edited: a `key = value` line inside a `[table]` header. A key that is
//! missing is inserted below its table's header; a table that is missing is appended at the end.
//! The caller re-parses the result and checks that it holds what was written
//! ([`super::space::Space::text`]), so a file that spells its tables otherwise (inline tables,
//! dotted keys) is refused, not silently misedited.

/// `text` with `key` of `[table]` set to `value` (TOML text, e.g. `4.000e2` or `[1.0, 2.0]`).
pub fn set_value(text: &str, table: &str, key: &str, value: &str) -> String {
    let mut current: Option<String> = None;
    let mut header_end: Option<usize> = None;
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        let start = offset;
        offset += line.len();
        let trimmed = line.trim_start();
        if trimmed.starts_with('[') {
            current = header_name(trimmed);
            if current.as_deref() == Some(table) {
                header_end = Some(offset);
            }
            continue;
        }
        if current.as_deref() != Some(table) {
            continue;
        }
        let Some(rest) = trimmed.strip_prefix(key) else {
            continue;
        };
        let after_key = rest.trim_start();
        if !after_key.starts_with('=') {
            continue;
        }
        // The value starts after '=' and its spaces; it may run over several lines (an array).
        let eq = start + (line.len() - trimmed.len()) + key.len() + (rest.len() - after_key.len());
        let vstart = eq + 1 + (after_key[1..].len() - after_key[1..].trim_start().len());
        let vend = vstart + value_len(&text[vstart..]);
        return format!("{}{value}{}", &text[..vstart], &text[vend..]);
    }
    match header_end {
        // The key is missing from its table: the first line of the table.
        Some(at) => {
            let sep = if text[..at].ends_with('\n') { "" } else { "\n" };
            format!("{}{sep}{key} = {value}\n{}", &text[..at], &text[at..])
        }
        None => {
            let sep = if text.is_empty() || text.ends_with('\n') {
                ""
            } else {
                "\n"
            };
            format!("{text}{sep}\n[{table}]\n{key} = {value}\n")
        }
    }
}

/// The name of a `[table]` header line; `None` for `[[array.of.tables]]` (never edited here).
fn header_name(line: &str) -> Option<String> {
    if line.starts_with("[[") {
        return None;
    }
    let close = line.find(']')?;
    Some(line[1..close].trim().to_string())
}

/// The length of the value at the start of `s`, without the trailing spaces and comment: up to
/// the end of its line, or of the line that closes its brackets.
fn value_len(s: &str) -> usize {
    let (mut depth, mut end, mut in_str) = (0usize, 0usize, false);
    let mut chars = s.char_indices().peekable();
    while let Some((i, c)) = chars.next() {
        if in_str {
            if c == '\\' {
                chars.next();
            } else if c == '"' {
                in_str = false;
            }
            end = i + c.len_utf8();
            continue;
        }
        match c {
            '"' => in_str = true,
            '[' | '{' => depth += 1,
            ']' | '}' => depth = depth.saturating_sub(1),
            '#' => {
                // A comment: to the end of the line (inside a multi-line array, the value goes on).
                while let Some(&(_, n)) = chars.peek() {
                    if n == '\n' {
                        break;
                    }
                    chars.next();
                }
                continue;
            }
            '\n' if depth == 0 => break,
            _ => {}
        }
        if !c.is_whitespace() {
            end = i + c.len_utf8();
        }
    }
    end
}

#[cfg(test)]
mod tests {
    use super::set_value;

    #[test]
    fn replaces_a_scalar_and_keeps_its_comment() {
        let t = "ts = 0.001\n[weights]\nq_p = 400.0   # rad\nq_v = 1.0\n[noise]\nq_w = 1e-4\n";
        assert_eq!(
            set_value(t, "weights", "q_p", "1.000e3"),
            "ts = 0.001\n[weights]\nq_p = 1.000e3   # rad\nq_v = 1.0\n[noise]\nq_w = 1e-4\n"
        );
        assert_eq!(
            set_value(t, "noise", "q_w", "2.0"),
            t.replace("q_w = 1e-4", "q_w = 2.0")
        );
    }

    #[test]
    fn replaces_a_multi_line_array() {
        let t = "[weights]\nq_p = [\n  400.0, # shoulder\n  300.0,\n] # end\nr = 1.0\n";
        assert_eq!(
            set_value(t, "weights", "q_p", "[1.0, 2.0]"),
            "[weights]\nq_p = [1.0, 2.0] # end\nr = 1.0\n"
        );
    }

    #[test]
    fn a_key_of_another_table_or_a_longer_name_is_not_touched() {
        let t = "[goals]\nq_p = 1\n[weights]\nq_pp = 2\nq_p = 3\n";
        assert_eq!(
            set_value(t, "weights", "q_p", "9"),
            "[goals]\nq_p = 1\n[weights]\nq_pp = 2\nq_p = 9\n"
        );
    }

    #[test]
    fn inserts_a_missing_key_or_table() {
        let t = "[weights]\nq_p = 1\n[[schedule.axes]]\nvar = \"payload\"";
        assert_eq!(
            set_value(t, "weights", "q_i", "1e-3"),
            "[weights]\nq_i = 1e-3\nq_p = 1\n[[schedule.axes]]\nvar = \"payload\""
        );
        assert_eq!(
            set_value(t, "noise", "q_w", "1e-4"),
            format!("{t}\n\n[noise]\nq_w = 1e-4\n")
        );
    }
}
