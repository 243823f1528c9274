//! The error type of `carina-core`.

use std::path::PathBuf;

/// Errors raised by core types and the scene loader.
#[derive(Debug, thiserror::Error)]
pub enum CoreError {
    /// A file could not be read.
    #[error("{path}: cannot read file: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying I/O error.
        source: std::io::Error,
    },
    /// A file was read but its content is malformed; `field` names the offending element.
    #[error("{path}: field `{field}`: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// Dotted path of the field or element (e.g. `tissue.tumor.diameter_m`).
        field: String,
        /// What is wrong with it.
        message: String,
    },
    /// A value is out of its valid range; `field` names it.
    #[error(transparent)]
    Invalid(#[from] Invalid),
    /// Two buffers that must agree in size do not.
    #[error("size mismatch in {what}: expected {expected}, got {actual}")]
    SizeMismatch {
        /// What was being built.
        what: &'static str,
        /// The expected number of elements.
        expected: usize,
        /// The number of elements found.
        actual: usize,
    },
}

/// Result alias of `carina-core`.
pub type Result<T> = std::result::Result<T, CoreError>;

/// A value out of its valid range, named by where it came from and the field: the one
/// `Invalid` error every crate's error enum carries (as `Invalid(#[from] Invalid)`, displayed
/// transparently), with the `invalid(context, field, message)` shorthand from
/// [`impl_invalid!`](crate::impl_invalid).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{context}: field `{field}`: {message}")]
pub struct Invalid {
    /// Where the value came from (a file path, a function or a type name).
    pub context: String,
    /// The offending field or argument.
    pub field: String,
    /// What is wrong with it.
    pub message: String,
}

impl Invalid {
    /// An [`Invalid`] error.
    pub fn new(
        context: impl Into<String>,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Self {
            context: context.into(),
            field: field.into(),
            message: message.into(),
        }
    }
}

/// Gives an error enum that converts from [`Invalid`] (`Invalid(#[from] Invalid)`) the
/// shorthand `Error::invalid(context, field, message)`.
///
/// ```
/// #[derive(Debug, thiserror::Error)]
/// enum MyError {
///     #[error(transparent)]
///     Invalid(#[from] carina_core::error::Invalid),
/// }
/// carina_core::impl_invalid!(MyError);
/// let e = MyError::invalid("scene.toml", "planner.cuts", "must be ≥ 1");
/// assert_eq!(e.to_string(), "scene.toml: field `planner.cuts`: must be ≥ 1");
/// ```
#[macro_export]
macro_rules! impl_invalid {
    ($error:ty) => {
        impl $error {
            /// Shorthand for an `Invalid` error: `context` (a file, function or type name),
            /// the offending `field` and what is wrong with it.
            pub fn invalid(
                context: impl Into<String>,
                field: impl Into<String>,
                message: impl Into<String>,
            ) -> Self {
                $crate::error::Invalid::new(context, field, message).into()
            }
        }
    };
}

crate::impl_invalid!(CoreError);
