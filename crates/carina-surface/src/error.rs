//! The error type of `carina-surface`.

/// Errors raised when parsing a model name, fitting a surface or running the study.
#[derive(Debug, thiserror::Error)]
pub enum SurfaceError {
    /// A model name is not of the form `poly{M}{N}` with degrees 0..=10.
    #[error("model `{name}`: {message}")]
    BadModel {
        /// The name given.
        name: String,
        /// What is wrong with it.
        message: String,
    },
    /// The input has no usable points.
    #[error("{context}: the cloud has no valid points")]
    EmptyCloud {
        /// Which cloud or call.
        context: String,
    },
    /// Fewer points than the model has coefficients.
    #[error(
        "{context}: {points} points cannot determine the {coefficients} coefficients of {model}"
    )]
    TooFewPoints {
        /// Which cloud or call.
        context: String,
        /// Valid points given.
        points: usize,
        /// Coefficients of the model.
        coefficients: usize,
        /// The model name.
        model: String,
    },
    /// A point has a NaN or infinite coordinate where a finite one is required.
    #[error("{context}: point {index} is not finite ({x}, {y}, {z})")]
    NonFinite {
        /// Which cloud or call.
        context: String,
        /// Index of the point in the input.
        index: usize,
        /// Its coordinates.
        x: f64,
        /// Its coordinates.
        y: f64,
        /// Its coordinates.
        z: f64,
    },
    /// The points do not determine the surface (collinear, too few distinct (x, y) positions).
    #[error("{context}: the points are degenerate for {model} ({message})")]
    Degenerate {
        /// Which cloud or call.
        context: String,
        /// The model name.
        model: String,
        /// Details (which pivot failed, the extents).
        message: String,
    },
    /// An option is out of range.
    #[error("invalid option `{field}`: {message}")]
    InvalidOption {
        /// The option.
        field: String,
        /// What is wrong with it.
        message: String,
    },
    /// Writing a study output failed.
    #[error("{path}: cannot write: {source}")]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
}

/// Result alias of `carina-surface`.
pub type Result<T> = std::result::Result<T, SurfaceError>;
