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
pub const KINDS: &[KindInfo] = &[
    KindInfo {
        kind: Kind::Sequence,
        keyword: "sequence",
        btcpp: "ReactiveSequence",
        dot: "->",
        text: "-> Sequence",
        arity: Arity::Some,
        number: None,
        memory: Memory::Forgets,
    },
    KindInfo {
        kind: Kind::Fallback,
        keyword: "fallback",
        btcpp: "ReactiveFallback",
        dot: "?",
        text: "?  Fallback",
        arity: Arity::Some,
        number: None,
        memory: Memory::Forgets,
    },
    KindInfo {
        kind: Kind::MemorySequence,
        keyword: "memory_sequence",
        btcpp: "Sequence",
        dot: "->*",
        text: "->* MemorySequence",
        arity: Arity::Some,
        number: None,
        memory: Memory::Remembers,
    },
    KindInfo {
        kind: Kind::MemoryFallback,
        keyword: "memory_fallback",
        btcpp: "Fallback",
        dot: "?*",
        text: "?* MemoryFallback",
        arity: Arity::Some,
        number: None,
        memory: Memory::Remembers,
    },
    KindInfo {
        kind: Kind::Parallel,
        keyword: "parallel",
        btcpp: "Parallel",
        dot: "=>",
        text: "=> Parallel",
        arity: Arity::Some,
        number: Some(Number {
            name: "success",
            named: true,
            btcpp_port: "success_count",
            usage: "`parallel(success = K) { … }`, K of its children to succeed",
        }),
        memory: Memory::Remembers,
    },
    KindInfo {
        kind: Kind::Retry,
        keyword: "retry",
        btcpp: "RetryUntilSuccessful",
        dot: "retry",
        text: "Retry",
        arity: Arity::One,
        number: bare("attempts", "num_attempts", "`retry(N) { … }`, N attempts"),
        memory: Memory::Remembers,
    },
    KindInfo {
        kind: Kind::Repeat,
        keyword: "repeat",
        btcpp: "Repeat",
        dot: "repeat",
        text: "Repeat",
        arity: Arity::One,
        number: bare("cycles", "num_cycles", "`repeat(N) { … }`, N successes"),
        memory: Memory::Remembers,
    },
    KindInfo {
        kind: Kind::Timeout,
        keyword: "timeout",
        btcpp: "Timeout",
        dot: "timeout",
        text: "Timeout",
        arity: Arity::One,
        number: bare("ticks", "msec", "`timeout(T) { … }`, T ticks"),
        memory: Memory::Remembers,
    },
    KindInfo {
        kind: Kind::Inverter,
        keyword: "inverter",
        btcpp: "Inverter",
        dot: "!",
        text: "Inverter",
        arity: Arity::One,
        number: None,
        memory: Memory::Forgets,
    },
    KindInfo {
        kind: Kind::ForceSuccess,
        keyword: "force_success",
        btcpp: "ForceSuccess",
        dot: "force success",
        text: "ForceSuccess",
        arity: Arity::One,
        number: None,
        memory: Memory::Forgets,
    },
    KindInfo {
        kind: Kind::ForceFailure,
        keyword: "force_failure",
        btcpp: "ForceFailure",
        dot: "force failure",
        text: "ForceFailure",
        arity: Arity::One,
        number: None,
        memory: Memory::Forgets,
    },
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
