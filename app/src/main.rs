//! `walker`: see `walker --help`.

fn main() {
    let code = walker_app::cli::run(
        std::env::args_os(),
        &mut std::io::stdout().lock(),
        &mut std::io::stderr().lock(),
    );
    std::process::exit(code);
}
