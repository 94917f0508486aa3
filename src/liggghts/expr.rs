//! Arithmetic of LIGGGHTS `variable NAME equal EXPR`: numbers, `+ - * / % ^`, comparisons and
//! logic (`< <= > >= == != && || |^ !`), parentheses,
//! functions, `v_NAME` references and the thermo keywords and atom values an [`Env`] supplies.

/// What an expression may ask of the running script.
pub trait Env {
    /// The expression of variable `name` (for `v_name`).
    fn variable(&self, name: &str) -> Option<String>;
    /// A thermo keyword (`step`, `dt`, ...) or `None` if unsupported.
    fn keyword(&self, name: &str) -> Option<f64>;
    /// An atom value `x[id]`, `vx[id]`, ...
    fn atom_value(&self, name: &str, id: usize) -> Option<f64>;
    /// A group function: `bound(group, xmin)`, `count(group)`.
    fn group_function(&self, name: &str, args: &[String]) -> Option<f64>;
    /// `ramp(x, y)` fraction of the current run done: (step - begin) / (end - begin).
    fn ramp_fraction(&self) -> f64;
    /// `f_ID` (`k` = None) or `f_ID[k]` (k from 1): a fix's global scalar or vector value.
    fn fix_value(&self, id: &str, k: Option<usize>) -> Result<f64, String> {
        let _ = k;
        Err(format!(
            "'f_{id}' (fix output) cannot be evaluated by comminute"
        ))
    }
    /// `c_ID` or `c_ID[k]` (k from 1): a compute's global scalar or vector value.
    fn compute_value(&self, id: &str, k: Option<usize>) -> Result<f64, String> {
        let _ = k;
        Err(format!(
            "'c_{id}' (compute output) cannot be evaluated by comminute"
        ))
    }
}

/// Evaluates `text` (errors are plain messages; the caller adds the file and line).
pub fn evaluate(text: &str, env: &dyn Env) -> Result<f64, String> {
    eval_depth(text, env, 0)
}

fn eval_depth(text: &str, env: &dyn Env, depth: usize) -> Result<f64, String> {
    if depth > 32 {
        return Err(format!("variables nested too deep (a cycle?) in '{text}'"));
    }
    let mut p = Parser {
        s: text.as_bytes(),
        text,
        k: 0,
        env,
        depth,
    };
    let v = p.expr()?;
    p.ws();
    if p.k != p.s.len() {
        return Err(format!(
            "unexpected '{}' in expression '{text}'",
            &text[p.k..]
        ));
    }
    Ok(v)
}

struct Parser<'a> {
    s: &'a [u8],
    text: &'a str,
    k: usize,
    env: &'a dyn Env,
    depth: usize,
}

impl Parser<'_> {
    fn ws(&mut self) {
        while self.k < self.s.len() && self.s[self.k].is_ascii_whitespace() {
            self.k += 1;
        }
    }

    fn peek(&mut self) -> Option<u8> {
        self.ws();
        self.s.get(self.k).copied()
    }

    /// Two-byte operator `op` next (after blanks): consumes it.
    fn eat(&mut self, op: &[u8]) -> bool {
        self.ws();
        if self.s[self.k..].starts_with(op) {
            self.k += op.len();
            true
        } else {
            false
        }
    }

    /// `||` and `|^` (lowest precedence), then `&&`, `==` `!=`, `<` `<=` `>` `>=`, `+` `-`,
    /// `*` `/` `%`, `^`, unary `-` `!`: LAMMPS's order, each left to right. Truth is 1, false 0.
    fn expr(&mut self) -> Result<f64, String> {
        let mut v = self.and()?;
        loop {
            if self.eat(b"||") {
                let r = self.and()?;
                v = f64::from(v != 0.0 || r != 0.0);
            } else if self.eat(b"|^") {
                let r = self.and()?;
                v = f64::from((v != 0.0) != (r != 0.0));
            } else {
                return Ok(v);
            }
        }
    }

    fn and(&mut self) -> Result<f64, String> {
        let mut v = self.equality()?;
        while self.eat(b"&&") {
            let r = self.equality()?;
            v = f64::from(v != 0.0 && r != 0.0);
        }
        Ok(v)
    }

    fn equality(&mut self) -> Result<f64, String> {
        let mut v = self.relation()?;
        loop {
            if self.eat(b"==") {
                v = f64::from(v == self.relation()?);
            } else if self.eat(b"!=") {
                v = f64::from(v != self.relation()?);
            } else {
                return Ok(v);
            }
        }
    }

    fn relation(&mut self) -> Result<f64, String> {
        let mut v = self.sum()?;
        loop {
            if self.eat(b"<=") {
                v = f64::from(v <= self.sum()?);
            } else if self.eat(b">=") {
                v = f64::from(v >= self.sum()?);
            } else if self.eat(b"<") {
                v = f64::from(v < self.sum()?);
            } else if self.eat(b">") {
                v = f64::from(v > self.sum()?);
            } else {
                return Ok(v);
            }
        }
    }

    fn sum(&mut self) -> Result<f64, String> {
        let mut v = self.term()?;
        while let Some(c @ (b'+' | b'-')) = self.peek() {
            self.k += 1;
            let r = self.term()?;
            v = if c == b'+' { v + r } else { v - r };
        }
        Ok(v)
    }

    fn term(&mut self) -> Result<f64, String> {
        let mut v = self.power()?;
        while let Some(c @ (b'*' | b'/' | b'%')) = self.peek() {
            self.k += 1;
            let r = self.power()?;
            if c != b'*' && r == 0.0 {
                return Err(format!("division by zero in '{}'", self.text));
            }
            v = match c {
                b'*' => v * r,
                b'/' => v / r,
                _ => v % r,
            };
        }
        Ok(v)
    }

    fn power(&mut self) -> Result<f64, String> {
        let mut v = self.unary()?;
        while self.peek() == Some(b'^') {
            self.k += 1;
            let e = self.unary()?;
            v = v.powf(e);
        }
        Ok(v)
    }

    fn unary(&mut self) -> Result<f64, String> {
        match self.peek() {
            Some(b'-') => {
                self.k += 1;
                Ok(-self.unary()?)
            }
            Some(b'+') => {
                self.k += 1;
                self.unary()
            }
            Some(b'!') if self.s.get(self.k + 1) != Some(&b'=') => {
                self.k += 1;
                Ok(f64::from(self.unary()? == 0.0))
            }
            _ => self.primary(),
        }
    }

    fn ident(&mut self) -> &str {
        let start = self.k;
        while self.k < self.s.len()
            && (self.s[self.k].is_ascii_alphanumeric() || self.s[self.k] == b'_')
        {
            self.k += 1;
        }
        &self.text[start..self.k]
    }

    fn args(&mut self) -> Result<Vec<String>, String> {
        // After '(' : split at top-level commas up to the matching ')'.
        let mut depth = 0;
        let mut out = vec![String::new()];
        while self.k < self.s.len() {
            let c = self.s[self.k] as char;
            self.k += 1;
            match c {
                '(' => depth += 1,
                ')' if depth == 0 => {
                    return Ok(out.into_iter().map(|a| a.trim().to_string()).collect())
                }
                ')' => depth -= 1,
                ',' if depth == 0 => {
                    out.push(String::new());
                    continue;
                }
                _ => {}
            }
            if let Some(last) = out.last_mut() {
                last.push(c);
            }
        }
        Err(format!("missing ')' in '{}'", self.text))
    }

    fn primary(&mut self) -> Result<f64, String> {
        match self.peek() {
            Some(b'(') => {
                self.k += 1;
                let v = self.expr()?;
                if self.peek() != Some(b')') {
                    return Err(format!("missing ')' in '{}'", self.text));
                }
                self.k += 1;
                Ok(v)
            }
            Some(c) if c.is_ascii_digit() || c == b'.' => self.number(),
            Some(c) if c.is_ascii_alphabetic() || c == b'_' => {
                let name = self.ident().to_string();
                if self.s.get(self.k) == Some(&b'(') {
                    self.k += 1;
                    let args = self.args()?;
                    return self.function(&name, &args);
                }
                if self.s.get(self.k) == Some(&b'[') {
                    let close = self.text[self.k..]
                        .find(']')
                        .ok_or_else(|| format!("missing ']' in '{}'", self.text))?;
                    let inner = self.text[self.k + 1..self.k + close].trim().to_string();
                    self.k += close + 1;
                    for (prefix, fix) in [("f_", true), ("c_", false)] {
                        if let Some(id) = name.strip_prefix(prefix) {
                            let k = inner.parse::<usize>().map_err(|_| {
                                format!("'{name}[{inner}]': the index must be a number")
                            })?;
                            return if fix {
                                self.env.fix_value(id, Some(k))
                            } else {
                                self.env.compute_value(id, Some(k))
                            };
                        }
                    }
                    if let (Ok(id), false) = (inner.parse::<usize>(), name.contains('_')) {
                        return self.env.atom_value(&name, id).ok_or_else(|| {
                            format!("atom value '{name}[{inner}]' is not supported or no such atom")
                        });
                    }
                    return Err(format!(
                        "'{name}[{inner}]' (fix or compute output) cannot be evaluated by comminute"
                    ));
                }
                if let Some(v) = name.strip_prefix("v_") {
                    let e = self
                        .env
                        .variable(v)
                        .ok_or_else(|| format!("unknown variable 'v_{v}'"))?;
                    return eval_depth(&e, self.env, self.depth + 1);
                }
                if let Some(id) = name.strip_prefix("f_") {
                    return self.env.fix_value(id, None);
                }
                if let Some(id) = name.strip_prefix("c_") {
                    return self.env.compute_value(id, None);
                }
                match name.as_str() {
                    "PI" => Ok(std::f64::consts::PI),
                    _ => self
                        .env
                        .keyword(&name)
                        .ok_or_else(|| format!("unsupported keyword '{name}' in '{}'", self.text)),
                }
            }
            Some(c) => Err(format!("unexpected '{}' in '{}'", c as char, self.text)),
            None => Err(format!("expression '{}' ends too early", self.text)),
        }
    }

    fn number(&mut self) -> Result<f64, String> {
        let start = self.k;
        let s = self.s;
        while self.k < s.len() && (s[self.k].is_ascii_digit() || s[self.k] == b'.') {
            self.k += 1;
        }
        if self.k < s.len() && (s[self.k] == b'e' || s[self.k] == b'E') {
            let mut j = self.k + 1;
            if j < s.len() && (s[j] == b'+' || s[j] == b'-') {
                j += 1;
            }
            if j < s.len() && s[j].is_ascii_digit() {
                self.k = j;
                while self.k < s.len() && s[self.k].is_ascii_digit() {
                    self.k += 1;
                }
            }
        }
        let t = &self.text[start..self.k];
        t.parse::<f64>()
            .map_err(|_| format!("bad number '{t}' in '{}'", self.text))
    }

    fn function(&mut self, name: &str, args: &[String]) -> Result<f64, String> {
        let num = |k: usize| -> Result<f64, String> {
            let a = args
                .get(k)
                .ok_or_else(|| format!("{name}() needs more arguments"))?;
            eval_depth(a, self.env, self.depth + 1)
        };
        let one = |f: fn(f64) -> f64| -> Result<f64, String> {
            if args.len() != 1 {
                return Err(format!("{name}() takes one argument"));
            }
            Ok(f(num(0)?))
        };
        match name {
            "sqrt" => one(f64::sqrt),
            "exp" => one(f64::exp),
            "ln" => one(f64::ln),
            "log" => one(f64::log10),
            "abs" => one(f64::abs),
            "sin" => one(f64::sin),
            "cos" => one(f64::cos),
            "tan" => one(f64::tan),
            "asin" => one(f64::asin),
            "acos" => one(f64::acos),
            "atan" => one(f64::atan),
            "floor" => one(f64::floor),
            "ceil" => one(f64::ceil),
            "round" => one(f64::round),
            "atan2" => Ok(num(0)?.atan2(num(1)?)),
            "ramp" => {
                let (x, y) = (num(0)?, num(1)?);
                Ok(x + (y - x) * self.env.ramp_fraction())
            }
            "bound" | "count" | "xcm" | "vcm" | "fcm" | "mass" => {
                self.env.group_function(name, args).ok_or_else(|| {
                    format!(
                        "{name}({}) is not supported or names no group",
                        args.join(",")
                    )
                })
            }
            _ => Err(format!(
                "unsupported function '{name}()' in '{}'",
                self.text
            )),
        }
    }
}

/// An equal-style value as `${NAME}` puts it into a line: LAMMPS's `%.15g`.
pub fn format_g15(v: f64) -> String {
    super::printf::c_format("%.15g", v)
}

#[cfg(test)]
mod tests {
    use super::*;

    struct E;
    impl Env for E {
        fn variable(&self, name: &str) -> Option<String> {
            (name == "a").then(|| "2*3".into())
        }
        fn keyword(&self, name: &str) -> Option<f64> {
            (name == "step").then_some(10.0)
        }
        fn atom_value(&self, _: &str, _: usize) -> Option<f64> {
            None
        }
        fn group_function(&self, _: &str, _: &[String]) -> Option<f64> {
            None
        }
        fn ramp_fraction(&self) -> f64 {
            0.25
        }
    }

    #[test]
    fn arithmetic() {
        let ev = |s: &str| evaluate(s, &E).unwrap();
        assert_eq!(ev("1.0e9/(2.0*(1.0+0.25))"), 4e8);
        assert_eq!(ev("-0.5e-3"), -0.5e-3);
        // LAMMPS's order: left to right, unary minus before '^'.
        assert_eq!(ev("2^3^2"), 64.0);
        assert_eq!(ev("-2^2"), 4.0);
        assert_eq!(ev("2^-1"), 0.5);
        assert_eq!(ev("7%3"), 1.0);
        assert_eq!(ev("1+2<4 && 3>=3"), 1.0);
        assert_eq!(ev("1 == 2 || 2 != 2"), 0.0);
        assert_eq!(ev("!(1<2) |^ 1"), 1.0);
        assert_eq!(ev("2*3 <= 5"), 0.0);
        assert_eq!(ev("step > 9.5"), 1.0);
        assert_eq!(ev("v_a+step*2"), 26.0);
        assert_eq!(
            ev("0.001+(0.002-0.001)*ramp(0.0,1.0)"),
            0.001 + 0.001 * 0.25
        );
        assert!(evaluate("f_top[3]", &E).is_err());
        assert!(evaluate("1+", &E).is_err());
        assert!(evaluate("v_b", &E).is_err());
        assert_eq!(format_g15(0.0005), "0.0005");
        assert_eq!(format_g15(1e6), "1000000");
        assert_eq!(
            format_g15(-3.484801672941e-03).parse::<f64>(),
            Ok(-3.484801672941e-03)
        );
    }
}
