//! C's printf conversions of one number (`%g`, `%e`, `%f`, `%d` with flags, width and
//! precision), as LIGGGHTS writes its files and substitutes `${NAME}` (`%.15g`).

/// Formats `v` with the C conversion `spec` (`%[-+ 0][width][.prec](d|i|f|e|E|g|G)`), as
/// printf does.
pub fn c_format(spec: &str, v: f64) -> String {
    let s = spec.strip_prefix('%').unwrap_or(spec);
    let b = s.as_bytes();
    let mut k = 0;
    let (mut left, mut plus, mut space, mut zero) = (false, false, false, false);
    while k < b.len() && matches!(b[k], b'-' | b'+' | b' ' | b'0' | b'#') {
        match b[k] {
            b'-' => left = true,
            b'+' => plus = true,
            b' ' => space = true,
            b'0' => zero = true,
            _ => {}
        }
        k += 1;
    }
    let mut width = 0usize;
    while k < b.len() && b[k].is_ascii_digit() {
        width = width * 10 + (b[k] - b'0') as usize;
        k += 1;
    }
    let mut prec: Option<usize> = None;
    if k < b.len() && b[k] == b'.' {
        k += 1;
        let mut p = 0;
        while k < b.len() && b[k].is_ascii_digit() {
            p = p * 10 + (b[k] - b'0') as usize;
            k += 1;
        }
        prec = Some(p);
    }
    while k < b.len() && matches!(b[k], b'l' | b'h') {
        k += 1;
    }
    let conv = b.get(k).copied().unwrap_or(b'g');
    let rest = if k < b.len() { &s[k + 1..] } else { "" };
    let body = if !v.is_finite() {
        if v.is_nan() {
            "nan".to_string()
        } else if v > 0.0 {
            "inf".to_string()
        } else {
            "-inf".to_string()
        }
    } else {
        match conv {
            b'd' | b'i' => format!("{}", v as i64),
            b'f' | b'F' => format!("{:.*}", prec.unwrap_or(6), v),
            b'e' | b'E' => {
                let e = c_exp(v, prec.unwrap_or(6));
                if conv == b'E' {
                    e.to_uppercase()
                } else {
                    e
                }
            }
            _ => {
                let g = c_g(v, prec.unwrap_or(6));
                if conv == b'G' {
                    g.to_uppercase()
                } else {
                    g
                }
            }
        }
    };
    let body = if !body.starts_with('-') && plus {
        format!("+{body}")
    } else if !body.starts_with('-') && space {
        format!(" {body}")
    } else {
        body
    };
    let padded = if body.len() >= width {
        body
    } else if left {
        format!("{body:<width$}")
    } else if zero && v.is_finite() {
        let (sign, digits) = match body.strip_prefix(['-', '+', ' ']) {
            Some(d) => (&body[..1], d),
            None => ("", body.as_str()),
        };
        format!("{sign}{digits:0>w$}", w = width - sign.len())
    } else {
        format!("{body:>width$}")
    };
    format!("{padded}{rest}")
}

/// `%.{prec}e` as C writes it: at least two exponent digits with a sign.
fn c_exp(v: f64, prec: usize) -> String {
    let s = format!("{v:.prec$e}");
    let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
    let e: i32 = e.parse().unwrap_or(0);
    format!("{m}e{}{:02}", if e < 0 { '-' } else { '+' }, e.abs())
}

/// `%.{prec}g` as C writes it.
fn c_g(v: f64, prec: usize) -> String {
    let p = prec.max(1);
    if v == 0.0 {
        return if v.is_sign_negative() { "-0" } else { "0" }.to_string();
    }
    let s = format!("{v:.*e}", p - 1);
    let x: i32 = s
        .split_once('e')
        .and_then(|(_, e)| e.parse().ok())
        .unwrap_or(0);
    let strip = |t: String| -> String {
        if t.contains('.') {
            t.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            t
        }
    };
    if x < -4 || x >= p as i32 {
        let e = c_exp(v, p - 1);
        let (m, ex) = e.split_once('e').unwrap_or((&e, ""));
        format!("{}e{ex}", strip(m.to_string()))
    } else {
        strip(format!("{:.*}", (p as i32 - 1 - x) as usize, v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn printf_formats() {
        assert_eq!(c_format("%g", 0.0001), "0.0001");
        assert_eq!(c_format("%g", 0.00001), "1e-05");
        assert_eq!(c_format("%g", 123456.0), "123456");
        assert_eq!(c_format("%g", 1234567.0), "1.23457e+06");
        assert_eq!(c_format("%g", -0.01), "-0.01");
        assert_eq!(c_format("%14.8g", 1.5), "           1.5");
        assert_eq!(c_format("%8d", 42.0), "      42");
        assert_eq!(c_format("%.0f", 3.0), "3");
        assert_eq!(c_format("%.12e", 0.001), "1.000000000000e-03");
        assert_eq!(c_format("%g", 1e100), "1e+100");
        assert_eq!(c_format("%.3g", 99.96), "100");
        assert_eq!(
            c_format("%.15g", 0.00100015999999936),
            "0.00100015999999936"
        );
        assert_eq!(c_format("%.15g", 0.0005), "0.0005");
        assert_eq!(c_format("%.15g", 1e6), "1000000");
        assert_eq!(
            c_format("%.15g", -3.484801672941e-05),
            "-3.484801672941e-05"
        );
    }
}
