//! How the errors of the library become a [`CliError`], and so an exit
//! code: bad input (a file, a key, a value, an argument) exits with 2, a
//! failed computation with 1, an interrupt with 130.

use crate::cli::CliError;
use crate::run::RunError;
use crate::run::cosim::external::ExternalError;
use crate::run::cosim::orchestrate::CosimError;
use crate::run::cosim::soil_mpi::SoilMpiError;
use crate::run::cosim::soil_server::SoilServeError;
use crate::run::cosim::vehicle_proc::VehicleRunError;
use crate::run::ground::GroundError;
use crate::run::in_process::InProcessError;
use crate::run::open::OpenError;
use crate::run::passes::SimulatePassError;

impl From<GroundError> for CliError {
    fn from(e: GroundError) -> Self {
        match e {
            GroundError::Memory(m) => CliError::Memory(m),
            e => CliError::Failed(e.to_string()),
        }
    }
}

impl From<SimulatePassError> for CliError {
    fn from(e: SimulatePassError) -> Self {
        CliError::Failed(e.to_string())
    }
}

impl From<ExternalError> for CliError {
    fn from(e: ExternalError) -> Self {
        match e {
            ExternalError::NoFile { .. } => CliError::Usage(e.to_string()),
            e => CliError::Failed(e.to_string()),
        }
    }
}

impl From<CosimError> for CliError {
    fn from(e: CosimError) -> Self {
        match e {
            CosimError::Interrupted => CliError::Interrupted,
            CosimError::External(e) => e.into(),
            e => CliError::Failed(e.to_string()),
        }
    }
}

impl From<RunError> for CliError {
    fn from(e: RunError) -> Self {
        match e {
            RunError::Open(OpenError::Output(e)) | RunError::Finish(e) => CliError::Output(e),
            RunError::Open(OpenError::Resume(e)) | RunError::Marker(e) => CliError::Resume(e),
            RunError::InProcess(InProcessError::Build(e)) => e.into(),
            RunError::Cosim(e) => e.into(),
            e => CliError::Failed(e.to_string()),
        }
    }
}

impl From<SoilServeError> for CliError {
    fn from(e: SoilServeError) -> Self {
        match e {
            SoilServeError::Scenario(e) => CliError::Input(e),
            SoilServeError::Ground(e) => e.into(),
            e @ (SoilServeError::NoSoil { .. }
            | SoilServeError::TooLarge { .. }
            | SoilServeError::Token { .. }
            | SoilServeError::Mpi(SoilMpiError::NotBuilt)) => CliError::Usage(e.to_string()),
            e => CliError::Failed(e.to_string()),
        }
    }
}

impl From<VehicleRunError> for CliError {
    fn from(e: VehicleRunError) -> Self {
        match e {
            VehicleRunError::Scenario(e) => CliError::Input(e),
            e @ VehicleRunError::Vehicle { .. } => CliError::Failed(e.to_string()),
            e => CliError::Usage(e.to_string()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_interrupted_cosimulation_exits_with_130() {
        let e: CliError = CosimError::Interrupted.into();
        assert!(matches!(e, CliError::Interrupted));
        assert_eq!(e.exit_code(), 130);
    }

    #[test]
    fn an_interrupted_cosimulated_run_exits_with_130() {
        let e: CliError = RunError::Cosim(CosimError::Interrupted).into();
        assert!(matches!(e, CliError::Interrupted));
        assert_eq!(e.exit_code(), 130);
    }

    #[test]
    fn a_run_into_an_existing_folder_without_force_exits_with_2() {
        let e: CliError = RunError::Open(OpenError::Output(
            crate::io::output_dir::OutputError::Exists("out/quick".into()),
        ))
        .into();
        assert!(matches!(
            e,
            CliError::Output(crate::io::output_dir::OutputError::Exists(_))
        ));
        assert_eq!(e.exit_code(), 2);
    }

    #[test]
    fn an_in_process_grid_too_large_for_the_machine_exits_with_2() {
        let m = crate::run::memory::ensure_fits_in("the grid", 3.2e9, 2_000_000_000, "")
            .expect_err("too large");
        let e: CliError = RunError::InProcess(InProcessError::Build(GroundError::Memory(m))).into();
        assert!(matches!(e, CliError::Memory(_)));
        assert!(e.to_string().contains("the grid needs 3.2 GB"), "{e}");
        assert_eq!(e.exit_code(), 2);
    }

    #[test]
    fn an_external_vehicle_without_a_file_is_bad_input() {
        let e: CliError = CosimError::External(ExternalError::NoFile {
            vehicle: "van".into(),
            pass: "p1".into(),
        })
        .into();
        assert_eq!(e.exit_code(), 2);
        assert_eq!(
            e.to_string(),
            "vehicle van (pass p1): `command` needs a vehicle `file`"
        );
    }

    #[test]
    fn a_grid_too_large_for_the_soil_server_names_the_scenario_and_exits_with_2() {
        let m = crate::run::memory::ensure_fits_in("the grid", 3.2e9, 2_000_000_000, "")
            .expect_err("too large");
        let e = SoilServeError::TooLarge {
            file: "s.toml".into(),
            source: m,
        };
        assert!(
            e.to_string().starts_with("s.toml: the grid needs 3.2 GB"),
            "{e}"
        );
        assert_eq!(CliError::from(e).exit_code(), 2);
    }

    #[test]
    fn a_vehicle_failure_names_the_vehicle_the_pass_and_the_step() {
        let e = VehicleRunError::Vehicle {
            vehicle: "truck".into(),
            pass: "p1".into(),
            failure: Box::new(crate::run::cosim::vehicle_proc::VehicleFailure::OrchestratorDied),
        };
        assert_eq!(
            e.to_string(),
            "vehicle truck (pass p1): orchestrator: died; stopping"
        );
        assert_eq!(CliError::from(e).exit_code(), 1);
    }
}
