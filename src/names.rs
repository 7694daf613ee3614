//! What a name in a `.bts` file may be: the one rule the parser, the checker and every world's
//! vocabulary share.

/// The grammar's keywords (`keyword` in `grammar/bts.pest`): no name may be one of them, so no
/// world may call its sensors, skills or itself so (a test parses each as a name).
pub const KEYWORDS: &[&str] = &[
    "world",
    "use",
    "condition",
    "action",
    "goal",
    "learn",
    "true",
    "false",
];

/// The tree a file without goals runs: `tree main`, and the tree BT.CPP XML says to execute.
pub const MAIN_TREE: &str = "main";

/// A name a `.bts` file can write: a letter or `_`, then letters, digits and `_`, and not one of
/// the language's keywords. `what` says what it names, for the message.
pub fn check_name(what: &str, name: &str) -> Result<(), String> {
    let mut chars = name.chars();
    let ok = chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !ok {
        Err(format!(
            "{what} `{name}` is not a name a .bts file can write (a letter or `_`, then letters, digits and `_`)"
        ))
    } else if KEYWORDS.contains(&name) {
        Err(format!(
            "{what} `{name}` is a keyword of the .bts language ({}), which no name may be",
            KEYWORDS.join(", ")
        ))
    } else {
        Ok(())
    }
}

/// A condition's or action's name as part of a file name: a grounding `chase(cow)` becomes
/// `chase-cow` (`between(door, shelf)`: `between-door-shelf`), so that no file btc writes has
/// parentheses or spaces in its name; a name without arguments, which holds no `-`, is unchanged.
pub fn file_stem(name: &str) -> std::borrow::Cow<'_, str> {
    if !name.contains('(') {
        return std::borrow::Cow::Borrowed(name);
    }
    let mut s = String::with_capacity(name.len());
    for part in name.split(['(', ',', ')']) {
        let part = part.trim();
        if !part.is_empty() {
            if !s.is_empty() {
                s.push('-');
            }
            s.push_str(part);
        }
    }
    std::borrow::Cow::Owned(s)
}
