//! Options chosen by name (integrator, chamber equations, friction law, hydraulic valve): one
//! macro gives each such enum its list, its name and the case-insensitive lookup whose error
//! lists the names, so that every option is parsed by one rule.

/// `named_options!(Type, "what", { Type::A => "a", Type::B => "b" })` implements
/// `Type::ALL`, `Type::name(self)` and `Type::from_name(&str) -> Result<Type>` (an
/// [`crate::Error::Argument`] naming the value and listing the names).
macro_rules! named_options {
    ($ty:ty, $what:literal, { $($variant:path => $name:literal),+ $(,)? }) => {
        impl $ty {
            /// Every option, in the order of the names.
            pub const ALL: &'static [$ty] = &[$($variant),+];

            /// The name used in options and files.
            pub fn name(self) -> &'static str {
                match self {
                    $($variant => $name),+
                }
            }

            /// The option named `name` (case-insensitive), or an error listing the names.
            pub fn from_name(name: &str) -> $crate::Result<$ty> {
                Self::ALL.iter().copied().find(|k| k.name().eq_ignore_ascii_case(name)).ok_or_else(|| {
                    $crate::Error::Argument(format!(concat!($what, " \"{}\" is not supported; supported: {}"), name, [$($name),+].join(", ")))
                })
            }
        }
    };
}
pub(crate) use named_options;
