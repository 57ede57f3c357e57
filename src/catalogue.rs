//! Catalogues: enums whose every entry has a name (on the command line, in
//! files, in JSON and in the FMUs) and a line of description, declared once
//! with [`catalogue!`]. The enum, its `ALL`, `name`, `description`, its
//! serde form and its FMU codes all come from that one declaration, so an
//! entry cannot be in one list and missing from another.

/// What [`catalogue!`] declares; the generic helpers below work on any catalogue.
pub trait Catalogue: Copy + Eq + 'static {
    /// The enum's name, as serde calls it.
    const TYPE: &'static str;
    /// Every entry, in declaration order.
    const ENTRIES: &'static [Self];
    /// Every entry's name, in declaration order.
    const NAMES: &'static [&'static str];

    fn name(self) -> &'static str;
    fn description(self) -> &'static str;

    /// The entry's position in the declaration.
    fn index(self) -> usize {
        Self::ENTRIES
            .iter()
            .position(|&e| e == self)
            .expect("every entry is declared")
    }

    /// The entry called exactly `name`.
    fn named(name: &str) -> Option<Self> {
        Self::ENTRIES.iter().copied().find(|e| e.name() == name)
    }

    /// The code an FMU master passes for the entry: its 1-based position.
    fn code(self) -> i32 {
        self.index() as i32 + 1
    }

    fn from_code(code: i32) -> Option<Self> {
        let index = usize::try_from(code).ok()?.checked_sub(1)?;
        Self::ENTRIES.get(index).copied()
    }

    /// `a, b, c`: the names for an error message.
    fn names() -> String {
        Self::NAMES.join(", ")
    }
}

/// A catalogue's names as clap's possible values, each with its description:
/// the command line's values and help of any catalogue.
#[cfg(feature = "cli")]
pub fn possible_values<T: Catalogue>() -> clap::builder::PossibleValuesParser {
    (T::ENTRIES.iter())
        .map(|e| clap::builder::PossibleValue::new(e.name()).help(e.description()))
        .collect::<Vec<_>>()
        .into()
}

/// Declares a catalogue enum. Each entry is `Variant = "name": "description"`;
/// attributes (doc comments, derives) go on the enum and on the entries as
/// usual.
///
/// ```
/// use mrpedal::catalogue::Catalogue;
///
/// mrpedal::catalogue! {
///     /// What it is.
///     #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
///     pub enum Mode {
///         /// What this one does.
///         First = "first": "one line for help texts and model descriptions",
///         Second = "second": "another line",
///     }
/// }
///
/// assert_eq!(Mode::ALL, [Mode::First, Mode::Second]);
/// assert_eq!(Mode::Second.name(), "second");
/// assert_eq!(Mode::from_code(1), Some(Mode::First));
/// assert_eq!(Mode::names(), "first, second");
/// ```
///
/// It adds `ALL` (the array), `NAMES`, `const fn name`, `const fn
/// description`, [`Catalogue`] and `Display` (the name); the enum derives
/// `Clone, Copy, PartialEq, Eq` itself. Begun with `serde;`, the enum also
/// derives serde's `Serialize` and `Deserialize` by the same names (each
/// entry renamed to its name); a catalogue whose JSON names are other words
/// derives serde itself instead.
#[macro_export]
macro_rules! catalogue {
    (
        serde;
        $(#[$meta:meta])*
        $vis:vis enum $Enum:ident {
            $( $(#[$entry_meta:meta])* $Variant:ident = $name:literal : $description:expr ),+ $(,)?
        }
    ) => {
        $crate::catalogue! {
            $(#[$meta])*
            #[derive(::serde::Serialize, ::serde::Deserialize)]
            $vis enum $Enum {
                $( $(#[$entry_meta])* #[serde(rename = $name)] $Variant = $name : $description, )+
            }
        }
    };
    (
        $(#[$meta:meta])*
        $vis:vis enum $Enum:ident {
            $( $(#[$entry_meta:meta])* $Variant:ident = $name:literal : $description:expr ),+ $(,)?
        }
    ) => {
        $(#[$meta])*
        $vis enum $Enum {
            $( $(#[$entry_meta])* $Variant, )+
        }

        impl $Enum {
            pub const ALL: [$Enum; [$($name),+].len()] = [$($Enum::$Variant),+];
            pub const NAMES: [&'static str; [$($name),+].len()] = [$($name),+];

            /// The name on the command line, in files, in JSON and in the FMUs.
            pub const fn name(self) -> &'static str {
                match self { $($Enum::$Variant => $name,)+ }
            }

            /// One line: what the entry is.
            pub const fn description(self) -> &'static str {
                match self { $($Enum::$Variant => $description,)+ }
            }
        }

        impl $crate::catalogue::Catalogue for $Enum {
            const TYPE: &'static str = stringify!($Enum);
            const ENTRIES: &'static [Self] = &$Enum::ALL;
            const NAMES: &'static [&'static str] = &$Enum::NAMES;

            fn name(self) -> &'static str {
                $Enum::name(self)
            }

            fn description(self) -> &'static str {
                $Enum::description(self)
            }
        }

        impl ::std::fmt::Display for $Enum {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                f.write_str(self.name())
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::Catalogue;

    crate::catalogue! {
        serde;
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        enum Sample {
            First = "first-one": "the first",
            Second = "second_one": "the second",
        }
    }

    #[test]
    fn the_declaration_gives_names_descriptions_and_codes() {
        assert_eq!(Sample::ALL, [Sample::First, Sample::Second]);
        assert_eq!(Sample::Second.name(), "second_one");
        assert_eq!(Sample::First.description(), "the first");
        assert_eq!(Sample::Second.code(), 2);
        assert_eq!(Sample::from_code(1), Some(Sample::First));
        assert_eq!(Sample::from_code(0), None);
        assert_eq!(Sample::named("first-one"), Some(Sample::First));
        assert_eq!(<Sample as Catalogue>::names(), "first-one, second_one");
        assert_eq!(Sample::First.to_string(), "first-one");
    }

    #[test]
    fn serde_reads_and_writes_the_names() {
        let json = serde_json::to_string(&Sample::First).unwrap();
        assert_eq!(json, "\"first-one\"");
        assert_eq!(
            serde_json::from_str::<Sample>(&json).unwrap(),
            Sample::First
        );
        let wrong = serde_json::from_str::<Sample>("\"third\"")
            .unwrap_err()
            .to_string();
        assert!(
            wrong.contains("expected `first-one` or `second_one`"),
            "{wrong}"
        );
    }
}
