# GP fitting (vinet_lightning.control.gp.GPSettings): two 1-D GPs (left, right PWM) per terrain.
restarts: 2            # random L-BFGS restarts besides the data-driven start
max_iter: 200
hyperopt_points: 600   # pairs used to maximise the marginal likelihood (posterior uses all)
min_points: 30         # fewer pairs is an error
noise_floor: 1.0e-6    # lower bound of sigma_n^2
seed: 0
