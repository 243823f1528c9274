//! The label classes of the simulated camera's label image (`<stem>_label.png`), of the
//! synthetic datasets (COCO `category_id`) and of the perception model's output: one table of
//! ids for every crate that reads or writes a label.
//!
//! | id | class |
//! |---|---|
//! | 0 | background (nothing hit, grounding plate, black felt, chicken base block) |
//! | 1 | trachea wall |
//! | 2 | tumor (not charred) |
//! | 3 | char (any origin) |
//! | 4 | gripper jaws |
//! | 5 | cautery tool |

/// Label class ids.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum LabelClass {
    /// Background (also plate, felt, base block).
    Background = 0,
    /// Trachea.
    Trachea = 1,
    /// Tumor.
    Tumor = 2,
    /// Char.
    Char = 3,
    /// Gripper.
    Gripper = 4,
    /// Cautery tool.
    Tool = 5,
}

/// Class names indexed by label id.
pub const CLASS_NAMES: [&str; 6] = ["background", "trachea", "tumor", "char", "gripper", "tool"];

/// The object classes (ids 1..=5), in id order.
pub const OBJECT_CLASSES: [LabelClass; 5] = [
    LabelClass::Trachea,
    LabelClass::Tumor,
    LabelClass::Char,
    LabelClass::Gripper,
    LabelClass::Tool,
];

impl LabelClass {
    /// The id in label images and model outputs.
    pub const fn id(self) -> u8 {
        self as u8
    }

    /// The class name (as in the datasets' `categories`).
    pub const fn name(self) -> &'static str {
        CLASS_NAMES[self as usize]
    }
}

/// Number of label classes (ids `0..LABEL_CLASS_COUNT`).
pub const LABEL_CLASS_COUNT: usize = CLASS_NAMES.len();
