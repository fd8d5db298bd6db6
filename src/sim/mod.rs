pub mod wheel_soil;
