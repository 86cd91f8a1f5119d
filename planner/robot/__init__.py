"""Layer 2: URDF -> immutable SRS robot model, analytic arm-angle IK, joint-limit Ψ sets."""
