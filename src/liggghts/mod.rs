//! The LIGGGHTS bridge: a LIGGGHTS input script of the bonded subset run natively
//! ([`script`], with the arithmetic of its variables in [`expr`] and C's number formats in
//! [`printf`]), and the reference cases of data/reference/liggghts/ loaded from their params.json ([`reference_case`]); a
//! comminute plate scene written as a LIGGGHTS input ([`export`]) and runs compared ([`compare`]).

pub mod compare;
pub mod export;
pub mod expr;
pub mod printf;
pub mod reference_case;
pub mod script;
pub mod side_by_side;
