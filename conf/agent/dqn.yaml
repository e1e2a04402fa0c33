# Single-agent DQN: one learner over the 16 joint actions, 240 hidden nodes, summed reward.
kind: dqn
hidden: [240, 240, 240]
lr: 1.0e-4
gamma: 0.95
batch_size: 100
buffer_size: 10000
eps_start: 1.0
eps_decay: 0.9995
eps_min: 0.01
target_update_steps: 200
learning_starts: 100   # assumption: the paper does not say when learning starts
double_dqn: false
loss: mse
