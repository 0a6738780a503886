import pytest


@pytest.fixture
def client():
    from robots.world import bullet_client

    c = bullet_client()
    yield c
    c.disconnect()
