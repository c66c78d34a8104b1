"""Initial-trajectory generators (seeders), one module each, behind ``framework.planning.seeder.Seeder``."""
