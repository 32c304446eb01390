//! Solves CAREs read from a text file, for cross-checks against other solvers
//! (tests/test_care_scipy.py). No JSON despite the name: the workspace has no serde.
//!
//! Input, whitespace-separated, any number of cases until the end of the file:
//! `n m`, then A (n×n), B (n×m), Q (n×n) and R (m×m), each row-major.
//! Output per case: `ok <n> <sign iterations> <polish steps> <relative residual>` followed by
//! the n rows of P, or one line `error <message>`. Exit status 2 on unreadable input.
//!
//! Usage: `cargo run --release -p twr-control --example care_json -- FILE`

use std::process::ExitCode;

use nalgebra::DMatrix;
use twr_control::care::solve_care;

fn main() -> ExitCode {
    let Some(path) = std::env::args().nth(1) else {
        eprintln!("usage: care_json FILE");
        return ExitCode::from(2);
    };
    match run(&path) {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("care_json: {path}: {message}");
            ExitCode::from(2)
        }
    }
}

fn run(path: &str) -> Result<(), String> {
    let text = std::fs::read_to_string(path).map_err(|e| e.to_string())?;
    let mut tokens = text.split_whitespace();
    let mut case = 0;
    while let Some(first) = tokens.next() {
        let n = parse_dim(first)?;
        let m = parse_dim(tokens.next().ok_or("missing m")?)?;
        let mut matrix = |rows: usize, cols: usize, name: &str| -> Result<DMatrix<f64>, String> {
            let values = (0..rows * cols)
                .map(|_| {
                    let token = tokens
                        .next()
                        .ok_or(format!("case {case}: {name} is truncated"))?;
                    token
                        .parse::<f64>()
                        .map_err(|e| format!("case {case}: {name}: {token:?}: {e}"))
                })
                .collect::<Result<Vec<_>, _>>()?;
            Ok(DMatrix::from_row_slice(rows, cols, &values))
        };
        let a = matrix(n, n, "A")?;
        let b = matrix(n, m, "B")?;
        let q = matrix(n, n, "Q")?;
        let r = matrix(m, m, "R")?;
        match solve_care(&a, &b, &q, &r) {
            Ok(s) => {
                println!(
                    "ok {n} {} {} {:e}",
                    s.iterations, s.polish_iterations, s.relative_residual
                );
                for row in s.p.row_iter() {
                    // {:e} prints the shortest representation that reads back exactly.
                    let row: Vec<String> = row.iter().map(|x| format!("{x:e}")).collect();
                    println!("{}", row.join(" "));
                }
            }
            Err(e) => println!("error {e}"),
        }
        case += 1;
    }
    Ok(())
}

fn parse_dim(token: &str) -> Result<usize, String> {
    token
        .parse()
        .map_err(|e| format!("dimension {token:?}: {e}"))
}
