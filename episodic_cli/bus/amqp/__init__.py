"""The bus over RabbitMQ (AMQP 0-9-1, through pika): `AmqpBus` (bus.py) on a Link to the broker
(link.py), a keeper that reconnects it (keeper.py) and an inbox that dispatches deliveries
(inbox.py).

Nothing is imported here, so pika is loaded only when a broker URL is given
(`episodic_cli.bus.connect`).
"""
