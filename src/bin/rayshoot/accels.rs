//! `rayshoot accels`: the registry of ray shooting algorithms, a line
//! each.

use rsa::accel;

use crate::Fail;

pub(crate) fn run() -> Result<(), Fail> {
    let entries = accel::registry();
    let width = entries.iter().map(|e| e.name.len()).max().unwrap_or(0);
    let mut s = String::new();
    for e in entries {
        let default = if e.name == accel::DEFAULT {
            " (default)"
        } else {
            ""
        };
        s.push_str(&format!("{:<width$}  {}{default}\n", e.name, e.about));
    }
    print!("{s}");
    Ok(())
}
