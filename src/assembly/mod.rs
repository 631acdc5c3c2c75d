//! Assembly of the monolithic TPM system: unknown layout, sparsity, residual and Jacobian.

pub mod column_system;
pub mod dof_map;
pub mod flow_jacobian;
pub mod mechanics_cache;
pub mod mechanics_element;
pub mod sample_state;
pub mod sparsity;
pub mod stabilization;
pub mod tpm_system;
pub mod transport_sweep;
