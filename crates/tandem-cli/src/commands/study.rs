//! `tandem study export DB -o FILE`: a study's finished episodes as JSON lines, the format
//! `tandem simulate --traces` writes with the study's fields, which `tandem fit` reads.

use std::process::ExitCode;

use anyhow::Result;
use tandem_io::{Output, database_to_read};

use crate::cli::StudyCommand;

/// `tandem study`.
pub fn study(command: StudyCommand) -> Result<ExitCode> {
    match command {
        StudyCommand::Export(args) => {
            let output = Output::flag("-o", &args.output);
            output.check([&args.db])?;
            let db = database_to_read(&args.db)?;
            let lines = tandem_studio::store::export(&db)?;
            output.write_bytes(lines.as_bytes())?;
            eprintln!(
                "wrote {} episodes to {}",
                lines.lines().count(),
                args.output.display()
            );
            Ok(ExitCode::SUCCESS)
        }
    }
}
