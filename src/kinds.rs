//! The inner node kinds of a tree (composites and decorators), one row each: how the language,
//! BehaviorTree.CPP, DOT and the text tree write a kind, how many children it takes, its number, and
//! whether it keeps state between ticks. The checker, the emitters and the BT.CPP importer read this
//! table; a new kind is a row here, a variant of `ir::Node`, its tick and its ACC rule.

/// An inner node kind, without its number. Its row is `KINDS[kind as usize]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Kind {
    Sequence,
    Fallback,
    MemorySequence,
    MemoryFallback,
    Parallel,
    Retry,
    Repeat,
    Timeout,
    Inverter,
    ForceSuccess,
    ForceFailure,
}

/// How many children a kind takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Arity {
    /// A composite: one or more.
    Some,
    /// A decorator: exactly one.
    One,
}

/// Whether a kind keeps something from one tick to the next (which child was running, how many
/// attempts or ticks have passed): a tree without such nodes ticks every tick afresh.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Memory {
    Forgets,
    Remembers,
}

/// How a kind's number is written, in the language and in BT.CPP.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Number {
    /// Its name in the tree JSON and the language (`parallel(success = K)`).
    pub name: &'static str,
    /// Whether the language writes it named (`success = K`) or bare (`retry(N)`).
    pub named: bool,
    /// BT.CPP's port that carries it.
    pub btcpp_port: &'static str,
    /// How it is written, for hints.
    pub usage: &'static str,
}

/// One row of the table.
#[derive(Clone, Copy, Debug)]
pub struct KindInfo {
    pub kind: Kind,
    /// The language's keyword, and the tree JSON's `kind`.
    pub keyword: &'static str,
    /// BT.CPP's tag.
    pub btcpp: &'static str,
    /// DOT's label.
    pub dot: &'static str,
    /// The text tree's label.
    pub text: &'static str,
    pub arity: Arity,
    pub number: Option<Number>,
    pub memory: Memory,
}

const fn row(
    kind: Kind,
    keyword: &'static str,
    btcpp: &'static str,
    dot: &'static str,
    text: &'static str,
    arity: Arity,
    number: Option<Number>,
    memory: Memory,
) -> KindInfo {
    KindInfo {
        kind,
        keyword,
        btcpp,
        dot,
        text,
        arity,
        number,
        memory,
    }
}

const fn bare(name: &'static str, btcpp_port: &'static str, usage: &'static str) -> Option<Number> {
    Some(Number {
        name,
        named: false,
        btcpp_port,
        usage,
    })
}

/// Every inner node kind, in the order of [`Kind`]. Reactive composites (the paper's, and BT.CPP's
/// `ReactiveSequence`) tick every child from the first each tick; the memory ones resume.
#[rustfmt::skip]
pub const KINDS: &[KindInfo] = &[
    row(Kind::Sequence, "sequence", "ReactiveSequence", "->", "-> Sequence", Arity::Some, None, Memory::Forgets),
    row(Kind::Fallback, "fallback", "ReactiveFallback", "?", "?  Fallback", Arity::Some, None, Memory::Forgets),
    row(Kind::MemorySequence, "memory_sequence", "Sequence", "->*", "->* MemorySequence", Arity::Some, None, Memory::Remembers),
    row(Kind::MemoryFallback, "memory_fallback", "Fallback", "?*", "?* MemoryFallback", Arity::Some, None, Memory::Remembers),
    row(
        Kind::Parallel,
        "parallel",
        "Parallel",
        "=>",
        "=> Parallel",
        Arity::Some,
        Some(Number {
            name: "success",
            named: true,
            btcpp_port: "success_count",
            usage: "`parallel(success = K) { … }`, K of its children to succeed",
        }),
        Memory::Remembers,
    ),
    row(Kind::Retry, "retry", "RetryUntilSuccessful", "retry", "Retry", Arity::One, bare("attempts", "num_attempts", "`retry(N) { … }`, N attempts"), Memory::Remembers),
    row(Kind::Repeat, "repeat", "Repeat", "repeat", "Repeat", Arity::One, bare("cycles", "num_cycles", "`repeat(N) { … }`, N successes"), Memory::Remembers),
    row(Kind::Timeout, "timeout", "Timeout", "timeout", "Timeout", Arity::One, bare("ticks", "msec", "`timeout(T) { … }`, T ticks"), Memory::Remembers),
    row(Kind::Inverter, "inverter", "Inverter", "!", "Inverter", Arity::One, None, Memory::Forgets),
    row(Kind::ForceSuccess, "force_success", "ForceSuccess", "force success", "ForceSuccess", Arity::One, None, Memory::Forgets),
    row(Kind::ForceFailure, "force_failure", "ForceFailure", "force failure", "ForceFailure", Arity::One, None, Memory::Forgets),
];

impl Kind {
    /// This kind's row.
    pub fn info(self) -> &'static KindInfo {
        &KINDS[self as usize]
    }

    /// The kind the language writes with this keyword.
    pub fn by_keyword(keyword: &str) -> Option<Kind> {
        KINDS.iter().find(|k| k.keyword == keyword).map(|k| k.kind)
    }

    /// The kind BT.CPP writes with this tag.
    pub fn by_btcpp(tag: &str) -> Option<Kind> {
        KINDS.iter().find(|k| k.btcpp == tag).map(|k| k.kind)
    }
}

/// The keywords of the node kinds, for the language reference and hints.
pub fn keywords() -> impl Iterator<Item = &'static str> {
    KINDS.iter().map(|k| k.keyword)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_row_is_at_its_kinds_place_and_every_spelling_is_unique() {
        for (i, k) in KINDS.iter().enumerate() {
            assert_eq!(k.kind as usize, i, "{} out of place", k.keyword);
        }
        let spellings: [fn(&KindInfo) -> &'static str; 4] =
            [|k| k.keyword, |k| k.btcpp, |k| k.dot, |k| k.text];
        for pick in spellings {
            let mut seen: Vec<&str> = KINDS.iter().map(pick).collect();
            seen.sort_unstable();
            seen.dedup();
            assert_eq!(seen.len(), KINDS.len());
        }
    }
}
