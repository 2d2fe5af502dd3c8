//! How the result record's fields read (store/record.rs and the types it holds). A field must be there:
//! serde would read a missing `Option` as none (`present` refuses that), and a missing number has no
//! default. JSON has no NaN, so serde_json writes
//! it as null (a residual velocity that is not known, an index of an undamaged plate); null reads
//! back as NaN.

use serde::{Deserialize, Deserializer};

/// An `Option` that may be null but not missing.
pub fn present<'de, D: Deserializer<'de>, T: Deserialize<'de>>(d: D) -> Result<Option<T>, D::Error> {
    Option::<T>::deserialize(d)
}

pub fn f64<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

pub fn vec<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    Ok(Vec::<Option<f64>>::deserialize(d)?.into_iter().map(|x| x.unwrap_or(f64::NAN)).collect())
}
